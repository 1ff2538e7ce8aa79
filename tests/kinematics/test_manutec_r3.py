"""The r3's DH table derived from the simulator's chain description."""

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.kinematics.manutec_r3 import MANUTEC_R3_DH, dh_from_chain

# the published chain (Modelica RobotR3, rotated to z up), written out here as the reference
OFFSETS = np.array([(0, 0, 0.351), (0.3, 0, 0.324), (0, 0, 0.65), (-0.155, 0, 0.414), (0, 0, 0.186), (0, 0, 0.125)])
AXES = np.array([(0, 0, 1), (0, 1, 0), (0, 1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1)], dtype=float)


def test_the_published_chain_derives_exactly_the_published_dh_table():
    table, flange = dh_from_chain(OFFSETS, AXES)
    for key in ("d", "a", "alpha", "theta_offset"):
        np.testing.assert_array_equal(table[key], MANUTEC_R3_DH[key], err_msg=key)
    # DH x6 = -x, z6 = z at q = 0: half a turn about the flange axis from joint 6's frame
    np.testing.assert_array_equal(flange, np.diag([-1.0, -1.0, 1.0]))
    np.testing.assert_array_equal(pl.kinematics.manutec_r3_kinematics().d, MANUTEC_R3_DH["d"])


def _chain_frames(offsets, axes, q):
    """World rotation and origin of the last joint frame by products of axis rotations (Rodrigues)."""
    R, p = np.eye(3), np.zeros(3)
    for offset, axis, angle in zip(offsets, axes, q):
        p = p + R @ offset
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        R = R @ (np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K)
    return R, p


def test_a_changed_chain_gives_dh_kinematics_that_follow_it(rng):
    offsets = OFFSETS.copy()
    offsets[0, 2] += 0.05  # a taller base, a longer shoulder offset and upper arm, another wrist offset
    offsets[1, 0] = 0.35
    offsets[2, 2] = 0.80
    offsets[3, 0] = -0.21
    offsets[4, 2] = 0.25
    offsets[5, 2] = 0.10
    table, flange = dh_from_chain(offsets, AXES)
    np.testing.assert_allclose(table["d"], [0.725, 0, 0, 0.664, 0, 0.10], atol=1e-15)
    np.testing.assert_allclose(table["a"], [0.35, 0.80, 0.21, 0, 0, 0], atol=1e-15)
    kin = pl.kinematics.Kinematics(**table)
    for q in rng.uniform(-3, 3, size=(20, 6)):
        R, p = _chain_frames(offsets, AXES, q)
        T = kin.frames(q)[6]
        np.testing.assert_allclose(T[:3, 3], p, atol=1e-12)
        np.testing.assert_allclose(T[:3, :3], R @ flange, atol=1e-12)


def test_a_rotated_wrist_axis_is_expressed_with_its_own_theta_offset():
    # joint 1 and the arm turned: the arm reaches along -y at q = 0 (theta offset of joint 1 -90 deg)
    Rz = np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1.0]])
    table, _ = dh_from_chain(OFFSETS @ Rz.T, AXES @ Rz.T)
    np.testing.assert_allclose(table["theta_offset"], np.radians([-90, -90, -90, 0, 0, 0]), atol=1e-15)
    np.testing.assert_allclose(table["a"], MANUTEC_R3_DH["a"], atol=1e-15)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda o, a: (o, np.vstack([[0, 1.0, 0], a[1:]])), r"joint 0 \(the first\) must turn about the world z axis through the origin"),
        (lambda o, a: (np.vstack([[0.1, 0, 0.351], o[1:]]), a), r"joint 0 \(the first\) must turn about the world z axis"),
        (lambda o, a: (o, np.vstack([a[:1], [[1.0, 0, 0]], a[2:]])), r"joint 2 must be parallel to joint 1"),
        (lambda o, a: (o, np.vstack([a[:3], [[0, 1.0, 0]], a[4:]])), r"joint 3 must be perpendicular to joint 2"),
        (lambda o, a: (np.vstack([o[:3], [[-0.155, 0.05, 0.414]], o[4:]]), a), r"not the r3's spherical-wrist layout .* got d3 = 0.05"),
        (lambda o, a: (np.vstack([o[:5], [[0.02, 0, 0.125]]]), a), r"got a5 = -0.02"),
        (lambda o, a: (o[:5], a[:5]), r"joint_offsets, joint_axes: expected shape \(6, 3\), got \(5, 3\) and \(5, 3\)"),
    ],
)
def test_a_chain_the_layout_cannot_express_is_refused(change, match):
    offsets, axes = change(OFFSETS.copy(), AXES.copy())
    with pytest.raises(ValueError, match=match):
        dh_from_chain(offsets, axes)
