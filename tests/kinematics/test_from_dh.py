"""Kinematics from a classical DH table: the UR5e's published table against hand-checked poses,
the Jacobian against finite differences, the numerical inverse; bad tables."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from jacobian_check import assert_jacobian_is_central_differences
from urdf_files import UR5E_DH, UR5E_LIMITS

import pathlearn as pl
from pathlearn.errors import LimitError, NonFiniteError, ShapeError
from pathlearn.kinematics import serial
from pathlearn.kinematics.manutec_r3 import MANUTEC_R3_DH

#: A rigid transform for the base and a tool rotation, neither the identity nor special.
_c, _s = np.cos(0.7), np.sin(0.7)
MOUNT = np.array(
    [
        [_c, -_s, 0.0, 0.4],
        [_s * np.cos(0.3), _c * np.cos(0.3), -np.sin(0.3), -0.2],
        [_s * np.sin(0.3), _c * np.sin(0.3), np.cos(0.3), 0.3],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
TOOL_ROTATION = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


@pytest.fixture(scope="module")
def ur5e():
    return pl.kinematics.from_dh(UR5E_DH)


@pytest.fixture(scope="module")
def arms():
    ur5e = {"a": UR5E_DH[:, 0], "alpha": UR5E_DH[:, 1], "d": UR5E_DH[:, 2], "theta_offset": UR5E_DH[:, 3]}
    r3 = {k: np.asarray(v) for k, v in MANUTEC_R3_DH.items()}
    return {
        "ur5e": pl.kinematics.from_dh(UR5E_DH, tool_offset=(0.0, 0.02, 0.15)),
        "ur5e moved": pl.kinematics.Kinematics(**ur5e, tool_offset=(0.05, 0.0, 0.1), base=MOUNT, tool_rotation=TOOL_ROTATION),
        "r3 moved": pl.kinematics.Kinematics(**r3, tool_offset=(0.0, 0.0, 0.25), base=MOUNT, tool_rotation=TOOL_ROTATION),
    }


# TCP positions worked out by hand from the published table (UR5E_DH): at q = 0 the arm lies
# along -x at the shoulder's height d1 = 0.1625; the forearm ends at x = a2 + a3 = -0.8172; the
# wrist offsets d4 = 0.1333 and d6 = 0.0996 go along -y, d5 = 0.0997 down. Flange axes at q = 0:
# x along x, y along z, z (the tool axis) along -y.
UR5E_POSES = [
    ("zero", [0, 0, 0, 0, 0, 0], [-0.8172, -0.2329, 0.0628]),
    # joint 1 +90 deg turns the arm about z: (x, y) -> (-y, x)
    ("base turned", [np.pi / 2, 0, 0, 0, 0, 0], [0.2329, -0.8172, 0.0628]),
    # joint 2 -90 deg raises the arm about -y: straight up, 0.1625 + 0.425 + 0.3922 = 0.9797 high,
    # the d5 offset now along -x
    ("arm up", [0, -np.pi / 2, 0, 0, 0, 0], [-0.0997, -0.2329, 0.9797]),
    # joint 3 +90 deg bends the forearm about -y: it hangs down from the elbow at x = -0.425, and
    # the d5 offset, downwards at q = 0, now points forwards (+x)
    ("forearm down", [0, 0, np.pi / 2, 0, 0, 0], [-0.425 + 0.0997, -0.2329, 0.1625 - 0.3922]),
    # joint 5 +90 deg turns d6 about -z (wrist 2): from -y to -x
    ("wrist turned", [0, 0, 0, 0, np.pi / 2, 0], [-0.8172 - 0.0996, -0.1333, 0.0628]),
    # joint 6 turns about the tool axis itself: the TCP stays
    ("tool turned", [0, 0, 0, 0, 0, 1.0], [-0.8172, -0.2329, 0.0628]),
]


@pytest.mark.parametrize(("label", "q", "expected"), UR5E_POSES, ids=[pose[0] for pose in UR5E_POSES])
def test_ur5e_reaches_the_hand_checked_poses(ur5e, label, q, expected):
    np.testing.assert_allclose(ur5e.position(np.array(q, dtype=float)), expected, rtol=0, atol=1e-12)


def test_ur5e_flange_axes_and_tool_offset_at_zero():
    kin = pl.kinematics.from_dh(UR5E_DH, tool_offset=(0.0, 0.0, 0.1))
    p, R = kin.forward(np.zeros(6))
    np.testing.assert_allclose(R, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(p, [-0.8172, -0.3329, 0.0628], atol=1e-12)  # 0.1 m further along -y
    assert kin.inverse_method == "numerical"


def test_from_dh_reads_the_columns_in_the_files_order():
    kin = pl.kinematics.from_dh(UR5E_DH, position_min=-UR5E_LIMITS, position_max=UR5E_LIMITS)
    np.testing.assert_array_equal(kin.a, UR5E_DH[:, 0])
    np.testing.assert_array_equal(kin.alpha, UR5E_DH[:, 1])
    np.testing.assert_array_equal(kin.d, UR5E_DH[:, 2])
    np.testing.assert_array_equal(kin.theta_offset, UR5E_DH[:, 3])
    np.testing.assert_array_equal(kin.position_max, UR5E_LIMITS)
    r3 = pl.kinematics.from_dh(np.column_stack([MANUTEC_R3_DH[k] for k in ("a", "alpha", "d", "theta_offset")]), tool_offset=pl.kinematics.DEFAULT_TOOL_OFFSET)
    q = np.random.default_rng(3).uniform(-3, 3, (20, 6))
    np.testing.assert_array_equal(r3.frames(q), pl.kinematics.manutec_r3_kinematics().frames(q))
    assert r3.inverse_method == "analytic"


def test_a_base_and_a_tool_rotation_move_and_turn_the_tcp(arms, rng):
    q = rng.uniform(-3, 3, (50, 6))
    plain = pl.kinematics.from_dh(UR5E_DH, tool_offset=(0.05, 0.0, 0.1))
    p, R = arms["ur5e moved"].forward(q)
    p0, R0 = plain.forward(q)
    np.testing.assert_allclose(p, p0 @ MOUNT[:3, :3].T + MOUNT[:3, 3], atol=1e-14)
    np.testing.assert_allclose(R, MOUNT[:3, :3] @ R0 @ TOOL_ROTATION, atol=1e-14)
    np.testing.assert_allclose(arms["ur5e moved"].frames(q)[:, 0], np.broadcast_to(MOUNT, (50, 4, 4)), atol=0)
    assert arms["r3 moved"].inverse_method == "analytic" and arms["ur5e moved"].inverse_method == "numerical"


@settings(max_examples=60, deadline=None)
@given(q=arrays(np.float64, 6, elements=st.floats(-3.0, 3.0)), arm=st.sampled_from(["ur5e", "ur5e moved", "r3 moved"]))
def test_jacobian_equals_central_differences(arms, q, arm):
    assert_jacobian_is_central_differences(arms[arm], q)


@settings(max_examples=100, deadline=None)
@given(q=arrays(np.float64, 6, elements=st.floats(-2.0, 2.0)))
def test_the_analytic_inverse_with_a_base_and_a_tool_rotation(arms, q):
    kin = arms["r3 moved"]
    assume(abs(np.sin(q[4])) > 1e-3)  # wrist singularity: q4 and q6 not separable
    p, R = kin.forward(q[None])
    np.testing.assert_allclose(kin.inverse(p, R, branch=kin.branch(q), q_ref=q)[0], q, atol=1e-8)


@settings(max_examples=200, deadline=None)
@given(
    q=arrays(np.float64, 6, elements=st.floats(-3.0, 3.0)),
    nudge=arrays(np.float64, 6, elements=st.floats(-0.05, 0.05)),
)
def test_numerical_inverse_of_forward_reaches_the_pose(arms, q, nudge):
    for arm in ("ur5e", "ur5e moved"):
        kin = arms[arm]
        # a start near a singularity may lead into another branch's valley (see the next tests)
        assume(np.linalg.svd(kin.jacobian(q), compute_uv=False)[-1] > 0.01)
        p, R = kin.forward(q[None])
        q_back = kin.inverse(p, R, q_ref=q + nudge)
        p2, R2 = kin.forward(q_back)
        np.testing.assert_allclose(p2, p, rtol=0, atol=1e-9)
        np.testing.assert_allclose(R2, R, rtol=0, atol=1e-9)


def test_numerical_inverse_without_a_reference_reaches_random_poses(ur5e):
    q = np.random.default_rng(11).uniform(-3, 3, (300, 6))
    p, R = ur5e.forward(q)
    solved = np.array([ur5e.inverse(p[k : k + 1], R[k : k + 1])[0] for k in range(300)])  # each from the starts' search
    p2, R2 = ur5e.forward(solved)
    np.testing.assert_allclose(p2, p, rtol=0, atol=1e-9)
    np.testing.assert_allclose(R2, R, rtol=0, atol=1e-9)


def test_a_path_is_followed_from_q_ref_and_each_sample_from_the_one_before(ur5e):
    q0 = np.array([0.3, -1.2, 1.4, -1.6, -1.5, 0.2])
    (x, y, z), R0 = ur5e.forward(q0)
    path = pl.paths.circle(center=(x, y + 0.1, z), radius=0.1, plane="horizontal", speed=0.25, orientation=R0, dt=0.004)
    q = pl.paths.to_joints(path, ur5e, q0=q0)
    p, R = ur5e.forward(q)
    np.testing.assert_allclose(p, path.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(R, path.rotation, rtol=0, atol=1e-9)
    assert np.abs(np.diff(q, axis=0)).max() < 0.05  # no branch change along the way
    np.testing.assert_allclose(q[0], q0, atol=1e-9)  # the path starts at q0's pose
    anywhere = pl.paths.to_joints(path, ur5e)  # no q0: the first sample from the fixed starts, on some branch
    np.testing.assert_allclose(ur5e.position(anywhere), path.position, rtol=0, atol=1e-9)


def test_a_path_through_the_wrist_singularity(ur5e):
    q = np.tile([0.2, -1.0, 1.2, -0.3, 0.0, 0.4], (80, 1))
    q[:, 4] = np.linspace(0.4, -0.4, 80)  # joint 5 through 0: joint 4 and 6 axes aligned
    p, R = ur5e.forward(q)
    q_back = ur5e.inverse(p, R, q_ref=q[0])
    p2, R2 = ur5e.forward(q_back)
    np.testing.assert_allclose(p2, p, rtol=0, atol=1e-9)
    np.testing.assert_allclose(R2, R, rtol=0, atol=1e-9)


def test_numerical_inverse_in_chunks_equals_one_pass(ur5e, monkeypatch):
    q = np.array([0.3, -1.2, 1.4, -1.6, -1.5, 0.2]) + np.linspace(0, 0.5, 100)[:, None] * [1, 0.5, -0.4, 0.3, 0.2, 1]
    p, R = ur5e.forward(q)
    chained, independent = ur5e.inverse(p, R, q_ref=q[0]), ur5e.inverse(p, R, q_ref=q + 0.01)
    monkeypatch.setattr(serial, "_CHUNK", 7)
    np.testing.assert_array_equal(ur5e.inverse(p, R, q_ref=q[0]), chained)
    np.testing.assert_array_equal(ur5e.inverse(p, R, q_ref=q + 0.01), independent)
    np.testing.assert_allclose(chained, q, atol=1e-8)


def test_numerical_inverse_names_the_sample_it_cannot_reach(ur5e):
    q = np.tile([0.3, -1.2, 1.4, -1.6, -1.5, 0.2], (5, 1))
    p, R = ur5e.forward(q)
    p[3] = [1.5, 0.0, 0.3]  # 1.5 m out: beyond the arm's reach of about 1 m
    with pytest.raises(
        LimitError,
        match=r"path: sample 3 at \[1.5, 0.0, 0.3\] m: the numerical inverse kinematics did not converge from the solution of sample 2 \(remaining error",
    ):
        ur5e.inverse(p, R, q_ref=q[0], name="path")
    with pytest.raises(LimitError, match=r"position: sample 3 .* did not converge from its q_ref"):
        ur5e.inverse(p, R, q_ref=q)
    with pytest.raises(LimitError, match=r"position: sample 0 at \[1.5, 0.0, 0.3\] m: the numerical inverse kinematics converged from none of its 36 starts"):
        ur5e.inverse(p[3:], R[3:])


def test_numerical_inverse_checks_the_joint_ranges_and_the_arguments(ur5e):
    tight = pl.kinematics.from_dh(UR5E_DH, position_min=np.full(6, -2.0), position_max=np.full(6, 2.0))
    q = np.tile([0.3, -1.2, 1.4, -1.6, -1.5, 0.2], (4, 1))
    q[2, 3] = -2.4
    p, R = tight.forward(q)
    with pytest.raises(LimitError, match="sample 2, joint 3 needs -2.4000 rad, below its range limit"):
        tight.inverse(p, R, q_ref=q)
    with pytest.raises(ValueError, match="branch: expected three signs"):
        ur5e.inverse(p, R, branch=(1, 0, 1))
    with pytest.raises(ShapeError, match=r"q_ref: expected shape \(6,\) or \(4, 6\)"):
        ur5e.inverse(p, R, q_ref=q[:2])
    bad = p.copy()
    bad[1, 2] = np.nan
    with pytest.raises(NonFiniteError, match="position: sample 1, coordinate 2 is nan"):
        ur5e.inverse(bad, R)
    np.testing.assert_array_equal(ur5e.branch(q), np.ones((4, 3)))  # no branches: to_joints' q0 works
    p0, R0, q0 = p.copy(), R.copy(), q.copy()
    ur5e.inverse(p, R, q_ref=q)
    np.testing.assert_array_equal(p, p0)
    np.testing.assert_array_equal(R, R0)
    np.testing.assert_array_equal(q, q0)


@pytest.mark.parametrize(
    ("table", "error", "match"),
    [
        (UR5E_DH[:5], ShapeError, r"table: expected 6 rows \(one per joint; pathlearn's Kinematics has six joints\), got 5 rows"),
        (np.vstack([UR5E_DH, UR5E_DH[:1]]), ShapeError, "table: expected 6 rows .* got 7 rows"),
        (UR5E_DH[:, :3], ShapeError, r"table: expected rows of 4 numbers \[a, alpha, d, theta_offset\], shape \(6, 4\), got shape \(6, 3\)"),
        (UR5E_DH.ravel(), ShapeError, r"got shape \(24,\)"),
        ([[0, 0, 0, 0]] * 5 + [[0, 0, 0]], ShapeError, "table: expected a DH table .* got a ragged list"),
        ("ur5e", ShapeError, "table: expected a DH table .* of real numbers, got str"),
        (np.where(np.arange(24).reshape(6, 4) == 13, np.nan, UR5E_DH), NonFiniteError, r"table: row 3, column 1 \(alpha\) is nan"),
        (np.where(np.arange(24).reshape(6, 4) == 22, np.inf, UR5E_DH), NonFiniteError, r"table: row 5, column 2 \(d\) is inf"),
    ],
)
def test_from_dh_refuses_a_bad_table(table, error, match):
    with pytest.raises(error, match=match):
        pl.kinematics.from_dh(table)


def test_from_dh_refuses_bad_keywords_and_leaves_the_table_alone():
    with pytest.raises(ShapeError, match="tool_offset: expected 3 values, got 2"):
        pl.kinematics.from_dh(UR5E_DH, tool_offset=(0, 0))
    with pytest.raises(ValueError, match="position_min, position_max: joint 2 has its minimum 1 rad above its maximum -1 rad"):
        pl.kinematics.from_dh(UR5E_DH, position_min=[-1, -1, 1, -1, -1, -1], position_max=[1, 1, -1, 1, 1, 1])
    with pytest.raises(NonFiniteError, match="position_max: joint 4 is nan"):
        pl.kinematics.from_dh(UR5E_DH, position_max=[1, 1, 1, 1, np.nan, 1])
    table = UR5E_DH.copy()
    pl.kinematics.from_dh(table)
    np.testing.assert_array_equal(table, UR5E_DH)


def test_kinematics_refuses_a_base_or_tool_rotation_that_is_not_rigid():
    dh = {k: np.asarray(v) for k, v in MANUTEC_R3_DH.items()}
    with pytest.raises(ShapeError, match=r"base: expected a rigid transform of shape \(4, 4\), got shape \(3, 3\)"):
        pl.kinematics.Kinematics(**dh, base=np.eye(3))
    with pytest.raises(ValueError, match=r"base: expected a rigid transform with last row \[0, 0, 0, 1\]"):
        pl.kinematics.Kinematics(**dh, base=2 * np.eye(4))
    with pytest.raises(ValueError, match=r"base\[:3, :3\]: expected a rotation matrix"):
        pl.kinematics.Kinematics(**dh, base=np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(NonFiniteError, match=r"base: element \[0, 3\] is nan"):
        pl.kinematics.Kinematics(**dh, base=np.where(np.arange(16).reshape(4, 4) == 3, np.nan, np.eye(4)))
    with pytest.raises(ValueError, match="tool_rotation: expected a rotation matrix"):
        pl.kinematics.Kinematics(**dh, tool_rotation=1.1 * np.eye(3))
