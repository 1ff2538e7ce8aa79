"""Kinematics from a URDF file: the r3 (written from the simulator's chain) and the UR5e (written
from its published DH table) against their DH kinematics, yourdfpy's own forward kinematics on
these and on arbitrary chains, finite differences, the inverses; files it cannot represent."""

import re
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from jacobian_check import assert_jacobian_is_central_differences
from urdf_files import DATA, FILES, UR5E_DH, UR5E_LIMITS, _joint, rpy, urdf

import pathlearn as pl
from pathlearn.errors import FormatError, ShapeError
from pathlearn.kinematics.dh import dh_from_axes
from pathlearn.kinematics.manutec_r3 import MANUTEC_R3_DH, dh_from_chain

yourdfpy = pytest.importorskip("yourdfpy")

R3_URDF = DATA / "manutec_r3.urdf"
UR5E_URDF = DATA / "ur5e.urdf"
TABLE_KEYS = ("d", "a", "alpha", "theta_offset")


@pytest.fixture(scope="module")
def ur5e():
    return pl.kinematics.from_dh(UR5E_DH)


def _yourdfpy_tip(path, tip, q, base="base_link"):
    """(n, 4, 4): tip link poses in the base link by yourdfpy's own forward kinematics."""
    model = yourdfpy.URDF.load(str(path), load_meshes=False)
    out = []
    for qk in np.atleast_2d(q):
        model.update_cfg(qk)
        out.append(model.get_transform(frame_to=tip, frame_from=base))
    return np.stack(out)


# ---------------------------------------------------------------------------------- data files
def test_the_committed_urdf_files_are_what_their_writer_writes():
    for filename, write in FILES.items():
        assert (DATA / filename).read_text() == write(), f"{filename}: run tests/kinematics/urdf_files.py"


# ---------------------------------------------------------------------------------- the r3
def test_the_r3_urdf_gives_the_r3_dh_table_and_kinematics(rng):
    kin = pl.kinematics.from_urdf(str(R3_URDF), tool_offset=pl.kinematics.DEFAULT_TOOL_OFFSET)
    for key in TABLE_KEYS:
        np.testing.assert_allclose(getattr(kin, key), MANUTEC_R3_DH[key], rtol=0, atol=1e-12, err_msg=key)
    np.testing.assert_array_equal(kin.base, np.eye(4))
    np.testing.assert_allclose(kin.tool_rotation, np.eye(3), atol=1e-15)  # the file's flange link is DH frame 6
    assert kin.inverse_method == "analytic"
    robot = pl.sim.ManutecR3()
    np.testing.assert_array_equal(kin.position_min, robot.limits.position_min)
    np.testing.assert_array_equal(kin.position_max, robot.limits.position_max)
    q = rng.uniform(-3, 3, (200, 6))
    np.testing.assert_allclose(kin.frames(q), robot.kinematics.frames(q), rtol=0, atol=1e-12)
    p, R = kin.forward(q)
    p_ref, R_ref = pl.kinematics.manutec_r3_kinematics().forward(q)
    np.testing.assert_allclose(p, p_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(R, R_ref, rtol=0, atol=1e-12)


def test_the_general_converter_agrees_with_the_r3_chain_converter(rng):
    # dh_from_chain (the simulator's, r3 layout only) and dh_from_axes (any six axes) on the same chains
    p = pl.sim.ManutecR3Parameters()
    offsets, axes = np.array(p.joint_offsets), np.array(p.joint_axes)
    for _ in range(5):
        changed = offsets.copy()
        changed[:, [0, 2]] *= rng.uniform(0.7, 1.3, (6, 2))  # other lengths, same layout
        changed[0, 0] = 0.0
        table, flange_rotation = dh_from_chain(changed, axes)
        tip = np.eye(4)
        tip[:3, :3], tip[:3, 3] = flange_rotation, changed.sum(axis=0)
        general, base, tip_in_flange = dh_from_axes(np.cumsum(changed, axis=0), axes, tip)
        for key in TABLE_KEYS:
            np.testing.assert_allclose(general[key], table[key], rtol=0, atol=1e-12, err_msg=key)
        np.testing.assert_array_equal(base, np.eye(4))
        np.testing.assert_allclose(tip_in_flange, np.eye(4), atol=1e-15)


# ---------------------------------------------------------------------------------- the UR5e
def test_ur5e_urdf_equals_its_dh_table(ur5e, rng):
    kin = pl.kinematics.from_urdf(UR5E_URDF)  # the tip: tool0 (the 'base' leaf is fixed to the base)
    for key in TABLE_KEYS:
        np.testing.assert_allclose(getattr(kin, key), getattr(ur5e, key), rtol=0, atol=1e-12, err_msg=key)
    np.testing.assert_array_equal(kin.position_min, -UR5E_LIMITS)
    np.testing.assert_array_equal(kin.position_max, UR5E_LIMITS)
    q = rng.uniform(-np.pi, np.pi, (200, 6))
    np.testing.assert_allclose(kin.frames(q), ur5e.frames(q), rtol=0, atol=1e-12)
    # the flange link: the same DH table, its axes as the tool rotation (x along the tool axis)
    flange = pl.kinematics.from_urdf(UR5E_URDF, tip_link="flange", tool_offset=(0.05, 0.0, 0.0))
    for key in TABLE_KEYS:
        np.testing.assert_allclose(getattr(flange, key), getattr(ur5e, key), rtol=0, atol=1e-12, err_msg=key)
    np.testing.assert_allclose(flange.tool_rotation, [[0, 1, 0], [0, 0, 1], [1, 0, 0]], atol=1e-15)
    p, R = flange.forward(q)
    p_tool0, R_tool0 = ur5e.forward(q)
    np.testing.assert_allclose(R, R_tool0 @ flange.tool_rotation, atol=1e-12)
    np.testing.assert_allclose(p, p_tool0 + 0.05 * R_tool0[:, :, 2], atol=1e-12)  # 5 cm along the flange's x: tool0's z


# ---------------------------------------------------------------------------------- yourdfpy
def test_both_urdfs_agree_with_yourdfpys_forward_kinematics(rng):
    q = rng.uniform(-3, 3, (30, 6))
    for path, tip in ((R3_URDF, "flange"), (UR5E_URDF, "tool0"), (UR5E_URDF, "flange")):
        kin = pl.kinematics.from_urdf(path, tip_link=tip)
        T = _yourdfpy_tip(path, tip, q)
        p, R = kin.forward(q)
        np.testing.assert_allclose(p, T[:, :3, 3], rtol=0, atol=1e-12, err_msg=f"{path.name} {tip}")
        np.testing.assert_allclose(R, T[:, :3, :3], rtol=0, atol=1e-12, err_msg=f"{path.name} {tip}")


def _random_urdf(rng, path, *, mount=True):
    """An arbitrary chain of six revolute joints: random origins (xyz, rpy), axes along random
    directions or along +-x, +-y, +-z, fixed joints between some of them, a mount and a tip turned
    anyhow, and a second leaf fixed to the base."""
    links, joints, parent = ["world_base", "decoration"], [_joint("deco", "fixed", "world_base", "decoration", (0.1, 0, 0))], "world_base"
    if mount:
        links.append("mount")
        joints.append(_joint("mount_joint", "fixed", parent, "mount", rng.uniform(-0.5, 0.5, 3), rng.uniform(-np.pi, np.pi, 3)))
        parent = "mount"
    for i in range(6):
        if rng.random() < 0.4:
            links.append(f"spacer_{i}")
            joints.append(_joint(f"spacer_joint_{i}", "fixed", parent, f"spacer_{i}", rng.uniform(-0.2, 0.2, 3), rng.uniform(-np.pi, np.pi, 3)))
            parent = f"spacer_{i}"
        if rng.random() < 0.5:
            axis = rng.normal(size=3)
        else:
            axis = np.eye(3)[rng.integers(3)] * rng.choice([-1.0, 1.0])
        links.append(f"link_{i + 1}")
        joints.append(
            _joint(f"joint_{i + 1}", "revolute", parent, f"link_{i + 1}", rng.uniform(-0.3, 0.3, 3), rng.uniform(-np.pi, np.pi, 3), axis, (-3.0, 3.0))
        )
        parent = f"link_{i + 1}"
    links.append("tip")
    joints.append(_joint("tip_joint", "fixed", parent, "tip", rng.uniform(-0.2, 0.2, 3), rng.uniform(-np.pi, np.pi, 3)))
    path.write_text(urdf("random", links, joints, "random chain"))
    return path


def test_arbitrary_chains_agree_with_yourdfpys_forward_kinematics(tmp_path):
    rng = np.random.default_rng(7)
    tool = np.array([0.02, -0.03, 0.15])
    for k in range(12):
        path = _random_urdf(rng, tmp_path / f"random_{k}.urdf", mount=k % 3 != 0)
        kin = pl.kinematics.from_urdf(path, tool_offset=tool)
        q = rng.uniform(-3, 3, (20, 6))
        T = _yourdfpy_tip(path, "tip", q, base="world_base")
        p, R = kin.forward(q)
        np.testing.assert_allclose(R, T[:, :3, :3], rtol=0, atol=1e-11, err_msg=path.name)
        np.testing.assert_allclose(p, T[:, :3, 3] + T[:, :3, :3] @ tool, rtol=0, atol=1e-11, err_msg=path.name)
        # the frames are rigid: the z axes of frames 0..5 are the joint axes, moving with the chain
        J = kin.jacobian(q[0])
        np.testing.assert_allclose(np.linalg.norm(J[3:], axis=0), 1.0, atol=1e-12)


def test_a_kuka_style_joint_1_turning_about_minus_z_moves_dh_frame_0(tmp_path):
    # ROS-Industrial KUKA files turn joint a1 about (0, 0, -1): DH frame 0 is the base turned
    # half a turn about x; the world frame stays the base link's
    text = R3_URDF.read_text().replace('<axis xyz="0.0 0.0 1.0"/>', '<axis xyz="0.0 0.0 -1.0"/>', 1)
    path = tmp_path / "r3_minus_z.urdf"
    path.write_text(text)
    kin = pl.kinematics.from_urdf(path)
    np.testing.assert_allclose(kin.base, np.diag([1.0, -1.0, -1.0, 1.0]), atol=1e-15)
    q = np.random.default_rng(2).uniform(-3, 3, (20, 6))
    T = _yourdfpy_tip(path, "flange", q)
    np.testing.assert_allclose(kin.forward(q)[0], T[:, :3, 3], atol=1e-12)
    r3 = pl.kinematics.manutec_r3_kinematics(tool_offset=(0, 0, 0))
    flipped = q.copy()
    flipped[:, 0] *= -1
    np.testing.assert_allclose(kin.position(q), r3.position(flipped), atol=1e-12)  # the same arm, joint 1 counted the other way


# ---------------------------------------------------------------------------------- Jacobians
def _mounted_r3(tmp_path_factory):
    """The r3 URDF on a tilted, shifted mount with its tool link turned: base and tool rotation not the identity."""
    text = R3_URDF.read_text()
    mount = _joint("mount_joint", "fixed", "floor", "base_link", (0.4, -0.2, 0.3), (0.2, -0.1, 0.7))
    tool = _joint("tool_joint", "fixed", "flange", "tool", (0.01, 0.02, 0.2), (0.3, 0.5, -1.1))
    text = text.replace('  <link name="base_link"/>', '  <link name="floor"/>\n  <link name="base_link"/>\n  <link name="tool"/>').replace(
        "</robot>", f"{mount}\n{tool}\n</robot>"
    )
    path = tmp_path_factory.mktemp("urdf") / "r3_mounted.urdf"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def mounted_r3_path(tmp_path_factory):
    return _mounted_r3(tmp_path_factory)


@pytest.fixture(scope="module")
def arms(mounted_r3_path):
    return {
        "r3 urdf": pl.kinematics.from_urdf(R3_URDF, tool_offset=(0.0, 0.0, 0.25)),
        "r3 mounted": pl.kinematics.from_urdf(mounted_r3_path, tool_offset=(0.03, 0.0, 0.1)),
        "ur5e dh": pl.kinematics.from_dh(UR5E_DH, tool_offset=(0.0, 0.02, 0.15)),
        "ur5e urdf flange": pl.kinematics.from_urdf(UR5E_URDF, tip_link="flange", tool_offset=(0.1, 0.0, 0.0)),
    }


def test_the_mounted_r3_keeps_the_analytic_inverse(arms, mounted_r3_path):
    kin = arms["r3 mounted"]
    assert kin.inverse_method == "analytic"
    assert np.abs(kin.base - np.eye(4)).max() > 0.1 and np.abs(kin.tool_rotation - np.eye(3)).max() > 0.1
    q = np.random.default_rng(4).uniform(-2.5, 2.5, (30, 6))
    T = _yourdfpy_tip(mounted_r3_path, "tool", q, base="floor")
    np.testing.assert_allclose(kin.forward(q)[1], T[:, :3, :3], atol=1e-12)
    np.testing.assert_allclose(kin.forward(q)[0], T[:, :3, 3] + T[:, :3, :3] @ [0.03, 0.0, 0.1], atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(q=arrays(np.float64, 6, elements=st.floats(-3.0, 3.0)), arm=st.sampled_from(["r3 urdf", "r3 mounted", "ur5e dh", "ur5e urdf flange"]))
def test_jacobian_equals_central_differences(arms, q, arm):
    assert_jacobian_is_central_differences(arms[arm], q)


# ---------------------------------------------------------------------------------- inverses
def test_numerical_inverse_of_the_urdf_arm_reaches_the_pose(arms, rng):
    kin = arms["ur5e urdf flange"]  # a tool rotation from the file's flange link
    q = rng.uniform(-3, 3, (300, 6))
    q = q[np.linalg.svd(kin.jacobian(q), compute_uv=False)[:, -1] > 0.01]
    along = q[0] + np.linspace(0, 0.6, 200)[:, None] * rng.uniform(-1, 1, 6)  # a smooth joint path
    for q_ref, target in ((q + rng.uniform(-0.05, 0.05, q.shape), q), (q[0], along)):  # each from its own start, or along the samples
        p, R = kin.forward(target)
        p2, R2 = kin.forward(kin.inverse(p, R, q_ref=q_ref))
        np.testing.assert_allclose(p2, p, rtol=0, atol=1e-9)
        np.testing.assert_allclose(R2, R, rtol=0, atol=1e-9)


def test_numerical_inverse_agrees_with_the_analytic_one_on_the_r3(arms, rng):
    kin = arms["r3 mounted"]
    q = rng.uniform(-2.0, 2.0, (100, 6))  # within the joint ranges
    q = q[np.linalg.svd(kin.jacobian(q), compute_uv=False)[:, -1] > 0.05]  # away from singularities: one solution near q
    p, R = kin.forward(q)
    analytic = np.array([kin.inverse(p[k : k + 1], R[k : k + 1], branch=kin.branch(q[k]), q_ref=q[k])[0] for k in range(len(q))])
    numerical = kin._numerical_chunk(p, R, q + 0.05, None, False, 0, "position")
    np.testing.assert_allclose(analytic, q, atol=1e-8)
    np.testing.assert_allclose(numerical, q, atol=1e-8)


# ---------------------------------------------------------------------------------- bad inputs
def _edit(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


R3_TEXT = R3_URDF.read_text()
TWO_TIPS = R3_TEXT.replace('  <link name="flange"/>', '  <link name="flange"/>\n  <link name="camera"/>').replace(
    "</robot>", _joint("camera_joint", "fixed", "link_3", "camera", (0.1, 0, 0)) + "\n</robot>"
)


@pytest.mark.parametrize(
    ("text", "kwargs", "match"),
    [
        (
            R3_TEXT.replace('name="joint_3" type="revolute"', 'name="joint_3" type="prismatic"'),
            {},
            r"joint 'joint_3' \('link_2' to 'link_3'\) is 'prismatic': only 'revolute' and 'fixed'",
        ),
        (
            R3_TEXT.replace('name="joint_6" type="revolute"', 'name="joint_6" type="continuous"'),
            {},
            r"joint 'joint_6' .* is 'continuous': only 'revolute' and 'fixed' joints .* \(it has no range; give it type 'revolute' with <limit lower upper>\)",
        ),
        (
            TWO_TIPS,
            {},
            r"expected one leaf link moved by the joints below base_link 'base_link' \(the arm's tip\), got several: \['flange', 'camera'\] \(pass tip_link\)",
        ),
        (TWO_TIPS, {"tip_link": "camera"}, r"expected 6 revolute joints from 'base_link' to 'camera' .* got 3: \['joint_1', 'joint_2', 'joint_3'\]"),
        (R3_TEXT, {"tip_link": "link_5"}, r"expected 6 revolute joints .* got 5"),
        (R3_TEXT, {"tip_link": "hand"}, r"tip_link 'hand' is not a link of the file \(links: \['base_link', 'link_1'"),
        (R3_TEXT, {"base_link": "floor"}, r"base_link 'floor' is not a link of the file"),
        (R3_TEXT, {"base_link": "link_2", "tip_link": "link_1"}, r"tip_link 'link_1' is not below base_link 'link_2'"),
        (
            re.sub(r"(joint_5.*?)<limit [^>]*/>", r"\1", R3_TEXT, flags=re.S),
            {},
            r"joint 'joint_5' .*: a revolute joint needs <limit lower=... upper=...> \(rad\)",
        ),
        (
            re.sub(r'(joint_5.*?lower=)"[^"]*"', r'\1"2.5"', R3_TEXT, flags=re.S),
            {},
            r"joint 'joint_5' .*: its <limit> must have finite lower <= upper, got lower=2.5",
        ),
        (
            R3_TEXT.replace('<axis xyz="0.0 1.0 0.0"/>', '<axis xyz="0.0 0.0 0.0"/>', 1),
            {},
            r"joint 'joint_2' .*: its <axis xyz> must be three finite numbers, not all zero",
        ),
        (R3_TEXT.replace('xyz="0.0 0.0 0.65"', 'xyz="0.0 nan 0.65"'), {}, r"joint 'joint_3' .*: its <origin> is not finite"),
        (R3_TEXT.replace('<child link="link_4"/>', '<child link="link_9"/>'), {}, r"joint 'joint_4': its child link 'link_9' is not in the file"),
        (
            R3_TEXT.replace('<joint name="joint_1" type="revolute">', '<joint name="joint_1" type="revolute">\n    <mimic joint="joint_2"/>'),
            {},
            r"joint 'joint_1' .* mimics joint 'joint_2'",
        ),
        (R3_TEXT.replace("</robot>", '  <link name="spare"/>\n</robot>'), {}, r"expected one root link, got 2: \['base_link', 'spare'\] \(pass base_link\)"),
        ("this is not xml", {}, r"not a readable URDF file"),
    ],
    ids=lambda v: None if isinstance(v, str) and len(v) < 80 else "",
)
def test_from_urdf_refuses_what_it_cannot_represent(tmp_path, text, kwargs, match):
    path = _edit(tmp_path, "robot.urdf", text)
    with pytest.raises(FormatError, match=rf"^{re.escape(str(path))}: {match}"):
        pl.kinematics.from_urdf(path, **kwargs)


def test_from_urdf_names_a_missing_file_and_a_missing_parser(tmp_path, monkeypatch):
    with pytest.raises(FileNotFoundError, match=r"path: no such file '.*nowhere.urdf'"):
        pl.kinematics.from_urdf(tmp_path / "nowhere.urdf")
    with pytest.raises(FileNotFoundError, match="path: no such file"):
        pl.kinematics.from_urdf(tmp_path)  # a folder
    with pytest.raises(ShapeError, match="tool_offset: expected 3 values"):
        pl.kinematics.from_urdf(R3_URDF, tool_offset=(0.0, 0.1))
    monkeypatch.setitem(sys.modules, "yourdfpy", None)  # import yourdfpy now raises ImportError
    with pytest.raises(ImportError, match=r'pip install "pathlearn\[urdf\]"'):
        pl.kinematics.from_urdf(R3_URDF)


def test_a_fixed_joint_between_revolutes_is_folded_in(tmp_path, rng):
    # joint_3's origin split into a fixed spacer and the rest: the same kinematics
    text = R3_TEXT.replace(
        '<parent link="link_2"/>\n    <child link="link_3"/>\n    <origin xyz="0.0 0.0 0.65" rpy="0.0 0.0 0.0"/>',
        '<parent link="spacer"/>\n    <child link="link_3"/>\n    <origin xyz="0.0 0.0 0.4" rpy="0.0 0.0 0.0"/>',
    )
    spacer = _joint("spacer_joint", "fixed", "link_2", "spacer", (0.0, 0.0, 0.25))
    text = text.replace('  <link name="flange"/>', '  <link name="flange"/>\n  <link name="spacer"/>').replace("</robot>", spacer + "\n</robot>")
    assert text != R3_TEXT
    kin = pl.kinematics.from_urdf(_edit(tmp_path, "spacer.urdf", text))
    q = rng.uniform(-3, 3, (50, 6))
    np.testing.assert_allclose(kin.frames(q), pl.kinematics.from_urdf(R3_URDF).frames(q), atol=1e-12)
    assert rpy(np.eye(3)) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("tilt", [1e-6, 1e-10, 1e-14])
def test_nearly_parallel_axes_are_exact_refused_or_parallel(tmp_path, tilt):
    # joint 3's axis turned by tilt out of parallel with joint 2's, about the line joining them:
    # their common normal is about 0.425 m / tilt away, and d2, d3 grow to match
    text = UR5E_URDF.read_text().replace('<origin xyz="-0.425 0.0 0.0" rpy="0.0 0.0 0.0"/>', f'<origin xyz="-0.425 0.0 0.0" rpy="0.0 {tilt!r} 0.0"/>')
    path = _edit(tmp_path, "tilted.urdf", text)
    if tilt == 1e-10:  # d of about 4e9 m: the DH product loses the millimetres
        with pytest.raises(
            FormatError, match=r"tilted.urdf: the DH table derived for joints \['joint_1', .*\] differs from the file's chain by .* nearly parallel joint axes"
        ):
            pl.kinematics.from_urdf(path)
        return
    kin = pl.kinematics.from_urdf(path)
    if tilt == 1e-6:  # exact, with the far common normal
        assert abs(kin.d[1]) == pytest.approx(0.425 / tilt, rel=1e-3)
    else:  # within PARALLEL_TOLERANCE: taken as parallel
        assert kin.d[1] == 0.0
    q = np.random.default_rng(5).uniform(-3, 3, (10, 6))
    np.testing.assert_allclose(kin.position(q), _yourdfpy_tip(path, "tool0", q)[:, :3, 3], atol=1e-9)
