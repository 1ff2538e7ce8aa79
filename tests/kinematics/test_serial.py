import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import pathlearn as pl
from pathlearn import _validation as validation
from pathlearn.errors import LimitError, NonFiniteError, ShapeError
from pathlearn.kinematics import serial

HOME = pl.kinematics.MANUTEC_R3_HOME
DOWNSIDE = pl.paths.ORIENTATIONS["downside"]


def _reference_frames(kin, q):
    """(n, 8, 4, 4): the DH product written out with numpy matrices, one transform at a time."""
    frames = []
    for qk in np.atleast_2d(q):
        T = [np.eye(4)]
        for i in range(6):
            th, d, a, al = qk[i] + kin.theta_offset[i], kin.d[i], kin.a[i], kin.alpha[i]
            Rz = np.array([[np.cos(th), -np.sin(th), 0, 0], [np.sin(th), np.cos(th), 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
            Rx = np.array([[1, 0, 0, 0], [0, np.cos(al), -np.sin(al), 0], [0, np.sin(al), np.cos(al), 0], [0, 0, 0, 1]])
            shift = np.eye(4)
            shift[:3, 3] = [a * np.cos(th), a * np.sin(th), d]  # Tz(d) Tx(a) after Rz: in the rotated x
            T.append(T[-1] @ shift @ Rz @ Rx)
        tool = np.eye(4)
        tool[:3, 3] = kin.tool_offset
        T.append(T[-1] @ tool)
        frames.append(np.stack(T))
    return np.stack(frames)


def test_frames_match_the_dh_product(r3_kinematics, rng):
    q = rng.uniform(-3, 3, (50, 6))
    expected = _reference_frames(r3_kinematics, q)
    np.testing.assert_allclose(r3_kinematics.frames(q), expected, atol=1e-14)
    p, R = r3_kinematics.forward(q)
    np.testing.assert_allclose(p, expected[:, 7, :3, 3], atol=1e-14)
    np.testing.assert_allclose(R, expected[:, 7, :3, :3], atol=1e-14)
    np.testing.assert_array_equal(r3_kinematics.position(q), p)
    np.testing.assert_allclose(r3_kinematics.wrist_centre(q), expected[:, 4, :3, 3], atol=1e-14)
    np.testing.assert_array_equal(r3_kinematics.frames(q[3]), r3_kinematics.frames(q)[3])


def test_zero_pose_matches_published_wrist_centre(r3_kinematics):
    # reference: the wrist is spherical, its centre 1.925 m above the base at q = 0,
    # 0.3 m shoulder offset minus 0.155 m elbow offset forward
    np.testing.assert_allclose(r3_kinematics.wrist_centre(np.zeros(6)), [0.145, 0.0, 1.925], atol=1e-12)
    # flange 0.125 m and tool 0.25 m further up along joint 6
    np.testing.assert_allclose(r3_kinematics.position(np.zeros(6)), [0.145, 0.0, 2.3], atol=1e-12)


def test_home_is_gripper_downside_with_joint4_at_zero(r3_kinematics):
    p, R = r3_kinematics.forward(HOME)
    np.testing.assert_allclose(R, pl.paths.ORIENTATIONS["downside"], atol=1e-12)
    assert HOME[3] == 0.0
    assert 0.8 < p[0] < 1.4 and abs(p[1]) < 1e-12 and 0.6 < p[2] < 1.4


def test_batched_and_single_agree(r3_kinematics, rng):
    q = rng.uniform(-2, 2, (5, 6))
    p, R = r3_kinematics.forward(q)
    for k in range(5):
        pk, Rk = r3_kinematics.forward(q[k])
        np.testing.assert_array_equal(pk, p[k])
        np.testing.assert_array_equal(Rk, R[k])


def _angular_from_rotations(R_plus, R_minus, h):
    W = (R_plus - R_minus) / (2 * h) @ ((R_plus + R_minus) / 2).T
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def test_jacobian_matches_finite_differences(r3_kinematics, rng):
    h = 1e-6
    for q in rng.uniform(-2.5, 2.5, (20, 6)):
        J = r3_kinematics.jacobian(q)
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            (p1, R1), (p0, R0) = r3_kinematics.forward(q + dq), r3_kinematics.forward(q - dq)
            np.testing.assert_allclose(J[:3, i], (p1 - p0) / (2 * h), atol=1e-8)
            np.testing.assert_allclose(J[3:, i], _angular_from_rotations(R1, R0, h), atol=1e-8)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, 6, elements=st.floats(-3.0, 3.0)))
def test_inverse_of_forward_round_trip(q):
    kin = pl.kinematics.manutec_r3_kinematics()
    if abs(np.sin(q[4])) < 1e-3:  # wrist singularity: q4 and q6 are not separable
        return
    p, R = kin.forward(q[None])
    q_back = kin.inverse(p, R, branch=kin.branch(q), q_ref=q)
    np.testing.assert_allclose(q_back[0], q, atol=1e-8)


def test_inverse_at_wrist_singularity_keeps_joint4(r3_kinematics):
    q = np.array([0.2, 0.3, 0.9, 0.4, 0.0, -0.3])
    p, R = r3_kinematics.forward(q[None])
    q_back = r3_kinematics.inverse(p, R, branch=r3_kinematics.branch(q), q_ref=q)
    np.testing.assert_allclose(q_back[0], q, atol=1e-9)


def test_every_branch_reaches_the_same_pose(r3_kinematics):
    # wrist centre near joint 1's axis (0.05 m behind it): both shoulders, both elbows and both
    # wrists reach it, eight distinct configurations
    q0 = np.array([0.3, -0.4, 0.5, 0.6, 0.8, -0.2])
    p, R = r3_kinematics.forward(q0[None])
    solutions = []
    for shoulder in (1, -1):
        for elbow in (1, -1):
            for wrist in (1, -1):
                q = r3_kinematics.inverse(p, R, branch=(shoulder, elbow, wrist))
                p2, R2 = r3_kinematics.forward(q)
                np.testing.assert_allclose(p2, p, atol=1e-10)
                np.testing.assert_allclose(R2, R, atol=1e-10)
                np.testing.assert_array_equal(r3_kinematics.branch(q[0]), [shoulder, elbow, wrist])
                solutions.append(q[0])
    assert len(solutions) == 8
    gaps = [np.abs(np.angle(np.exp(1j * (a - b)))).max() for i, a in enumerate(solutions) for b in solutions[i + 1 :]]
    assert min(gaps) > 0.1


def test_home_is_out_of_reach_for_the_backward_shoulder(r3_kinematics):
    p, R = r3_kinematics.forward(HOME[None])
    for elbow in (1, -1):
        for wrist in (1, -1):
            with pytest.raises(LimitError, match="position: sample 0 .* out of the arm's reach"):
                r3_kinematics.inverse(p, R, branch=(-1, elbow, wrist))
            r3_kinematics.inverse(p, R, branch=(1, elbow, wrist))


def test_unreachable_pose_names_the_sample(r3_kinematics):
    p, R = r3_kinematics.forward(np.tile(HOME, (3, 1)))
    p[2] = [4.0, 0.0, 1.0]
    with pytest.raises(LimitError, match="sample 2"):
        r3_kinematics.inverse(p, R)


def test_joint_ranges_are_checked(rng):
    kin = pl.kinematics.manutec_r3_kinematics(position_min=np.full(6, -2.0), position_max=np.full(6, 2.0))
    q = np.tile(HOME, (4, 1))
    q[3, 2] = 2.1
    p, R = kin.forward(q)
    with pytest.raises(LimitError, match="sample 3, joint 2"):
        kin.inverse(p, R, branch=kin.branch(HOME), q_ref=q)


def test_bad_shapes(r3_kinematics):
    with pytest.raises(ShapeError, match="q: expected 6 joints"):
        r3_kinematics.forward(np.zeros((2, 5)))
    with pytest.raises(ShapeError, match="position: expected shape"):
        r3_kinematics.inverse(np.zeros(3), np.eye(3))
    with pytest.raises(ValueError, match="q: sample 0, joint 1"):
        r3_kinematics.forward(np.array([0, np.nan, 0, 0, 0, 0.0]))


@pytest.fixture
def poses(r3_kinematics):
    q = np.tile(HOME, (8, 1))
    q[:, 0] = np.linspace(-0.2, 0.2, 8)
    return r3_kinematics.forward(q)


def test_inverse_names_the_bad_argument_and_sample(r3_kinematics, poses):
    p, R = poses
    bad_p = p.copy()
    bad_p[6, 2] = np.inf
    with pytest.raises(NonFiniteError, match="position: sample 6, coordinate 2 is inf"):
        r3_kinematics.inverse(bad_p, R)
    with pytest.raises(ShapeError, match="position: expected shape"):
        r3_kinematics.inverse(p[:, :2], R)
    with pytest.raises(ShapeError, match="position: expected .* of real numbers, got str"):
        r3_kinematics.inverse("far", R)
    with pytest.raises(ShapeError, match=r"rotation: expected shape \(3, 3\) or \(8, 3, 3\), got \(7, 3, 3\)"):
        r3_kinematics.inverse(p, R[:7])
    bad_R = R.copy()
    bad_R[4, 1, 0] = np.nan
    with pytest.raises(NonFiniteError, match=r"rotation: sample 4: element \[1, 0\] is nan"):
        r3_kinematics.inverse(p, bad_R)
    with pytest.raises(ValueError, match="branch: expected three signs"):
        r3_kinematics.inverse(p, R, branch=(1, 2, 1))
    with pytest.raises(ShapeError, match=r"q_ref: expected shape \(6,\) or \(8, 6\)"):
        r3_kinematics.inverse(p, R, q_ref=np.tile(HOME, (3, 1)))


@pytest.mark.parametrize(
    "scale, sample, message",
    [
        (0.0, 0, r"max \|R\^T R - I\| = 1\b"),  # the zero matrix
        (1.01, 3, r"max \|R\^T R - I\| = 0.0201"),
        (2.0, 7, r"max \|R\^T R - I\| = 3\b"),  # today's 'out of reach' for a reachable point
        (-1.0, 5, r"det R = -1 \(a reflection\)"),
    ],
)
def test_inverse_refuses_matrices_that_are_not_rotations(r3_kinematics, poses, scale, sample, message):
    p, R = poses
    bad = R.copy()
    bad[sample] *= scale
    with pytest.raises(ValueError, match=rf"rotation: sample {sample}: expected a rotation matrix \(orthonormal to 1e-06, det \+1\), got {message}"):
        r3_kinematics.inverse(p, bad)
    with pytest.raises(ValueError, match=rf"^rotation: expected a rotation matrix .* got {message}"):
        r3_kinematics.inverse(p, scale * DOWNSIDE)


def test_rotation_tolerance_is_the_stated_one(r3_kinematics, poses):
    p, R = poses
    # R (1 + e): R^T R - I = (2 e + e²) I
    r3_kinematics.inverse(p, R * (1 + 0.49e-6))
    with pytest.raises(ValueError, match="rotation: sample 0: expected a rotation matrix"):
        r3_kinematics.inverse(p, R * (1 + 0.51e-6))
    assert validation.ROTATION_TOLERANCE == 1e-6


def test_inverse_in_chunks_equals_one_pass(r3_kinematics, rng, monkeypatch):
    q = HOME + rng.uniform(-0.3, 0.3, (200, 6))
    p, R = r3_kinematics.forward(q)
    whole = r3_kinematics.inverse(p, R, branch=r3_kinematics.branch(HOME), q_ref=q)
    monkeypatch.setattr(serial, "_CHUNK", 17)
    np.testing.assert_array_equal(r3_kinematics.inverse(p, R, branch=r3_kinematics.branch(HOME), q_ref=q), whole)
    np.testing.assert_allclose(whole, q, atol=1e-8)
    far, bad_R = p.copy(), R.copy()
    far[150] = [4.0, 0.0, 1.0]
    with pytest.raises(LimitError, match="sample 150 at"):  # named by its place in the whole path
        r3_kinematics.inverse(far, R)
    bad_R[99] *= 1.01
    with pytest.raises(ValueError, match="rotation: sample 99:"):
        r3_kinematics.inverse(p, bad_R)


def test_inputs_are_not_modified(r3_kinematics):
    q = np.tile(HOME, (3, 1))
    p, R = r3_kinematics.forward(q)
    p0, R0, q0 = p.copy(), R.copy(), q.copy()
    r3_kinematics.inverse(p, R, q_ref=q)
    np.testing.assert_array_equal(p, p0)
    np.testing.assert_array_equal(R, R0)
    np.testing.assert_array_equal(q, q0)


def test_path_ending_exactly_at_the_wrist_singularity(r3_kinematics):
    # sin q5 = 0 exactly at the last sample: joint 4 must keep its value, not jump
    q5 = np.linspace(0.3, 0.0, 50)
    q = np.tile([0.1, 0.3, 1.0, 0.2, 0.0, -0.4], (50, 1))
    q[:, 4] = q5
    p, R = r3_kinematics.forward(q)
    path = pl.paths.sampled(p, dt=0.008, orientation=R)
    q_back = pl.paths.to_joints(path, r3_kinematics, q0=q[0])
    np.testing.assert_allclose(q_back, q, atol=1e-7)


def test_a_flip_through_the_base_axis_is_named_a_singularity(r3_kinematics):
    p0 = r3_kinematics.position(HOME)
    line = pl.paths.line((0.3, 0.0, p0[2]), (-0.3, 0.0, p0[2]), 0.1, settle=0.0)
    with pytest.raises(LimitError, match="jumps .* near a singularity"):
        pl.paths.to_joints(line, r3_kinematics, q0=HOME)


def test_forward_in_chunks_equals_one_pass(r3_kinematics, rng, monkeypatch):
    q = rng.uniform(-3, 3, (50, 6))
    p, R = r3_kinematics.forward(q)
    frames, wc = r3_kinematics.frames(q), r3_kinematics.wrist_centre(q)
    monkeypatch.setattr(serial, "_CHUNK", 7)
    p7, R7 = r3_kinematics.forward(q)
    np.testing.assert_array_equal(p7, p)
    np.testing.assert_array_equal(R7, R)
    np.testing.assert_array_equal(r3_kinematics.position(q), p)
    np.testing.assert_array_equal(r3_kinematics.wrist_centre(q), wc)
    np.testing.assert_array_equal(frames[:, 7, :3, 3], p)


def test_joint_ranges_name_the_sample_across_chunks(monkeypatch):
    kin = pl.kinematics.manutec_r3_kinematics(position_min=np.full(6, -2.0), position_max=np.full(6, 2.0))
    monkeypatch.setattr(serial, "_CHUNK", 3)
    q = np.tile(HOME, (8, 1))
    q[7, 1] = -2.5
    q[4, 2] = 2.1
    with pytest.raises(LimitError, match="sample 7, joint 1 needs -2.5000 rad, below"):  # below is checked first
        kin.check_range(q, name="q")
    q[7, 1] = 0.0
    with pytest.raises(LimitError, match="sample 4, joint 2 needs 2.1000 rad, above"):
        kin.check_range(q, name="q")
