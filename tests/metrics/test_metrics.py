import numpy as np
import pytest

import pathlearn as pl
from pathlearn.errors import ShapeError

HOME = pl.kinematics.MANUTEC_R3_HOME


@pytest.fixture(scope="module")
def circle_joints():
    kin = pl.kinematics.manutec_r3_kinematics()
    centre = kin.position(HOME) + [0.0, 0.1, 0.0]
    path = pl.paths.circle(center=centre, radius=0.1, speed=0.375, turns=2, settle=0.0)
    return kin, centre, path, pl.paths.to_joints(path, kin, q0=HOME)


def test_pure_time_lag_is_trailing_not_path_error(circle_joints):
    kin, _, path, q = circle_joints
    lag = 8
    q_act = np.vstack([np.repeat(q[:1], lag, axis=0), q[:-lag]])
    err = pl.metrics.path_errors(kin, q, q_act)
    assert err.path_max < 1e-6  # on the curve: only spline interpolation error
    np.testing.assert_allclose(err.trailing, err.pose, atol=1e-6)
    # at constant speed the lag of 64 ms is a chord of 24 mm on the circle of 0.1 m
    cruise = np.abs(path.speed - 0.375) < 1e-6
    chord = 2 * 0.1 * np.sin(0.375 * lag * path.dt / (2 * 0.1))
    np.testing.assert_allclose(err.pose[np.flatnonzero(cruise)[lag:]], chord, rtol=1e-6)


def test_radial_offset_is_path_error_not_trailing(circle_joints):
    kin, centre, path, q = circle_joints
    delta = 0.5e-3
    rel = path.position - centre
    wider = centre + rel * (1 + delta / 0.1)
    q_act = kin.inverse(wider, path.rotation, branch=kin.branch(HOME), q_ref=q)
    err = pl.metrics.path_errors(kin, q, q_act)
    np.testing.assert_allclose(err.path, delta, rtol=1e-4)
    np.testing.assert_allclose(err.pose, delta, rtol=1e-9)
    assert err.trailing_max < 1e-6


def test_joint_errors_and_table_hand_case(circle_joints):
    kin, _, _, q = circle_joints
    q_act = q + [1e-3, -2e-3, 0, 0, 0, 0]
    err = pl.metrics.path_errors(kin, q, q_act)
    np.testing.assert_allclose(err.joint_mean, [1e-3, 2e-3, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(err.joint_max, [1e-3, 2e-3, 0, 0, 0, 0], atol=1e-15)
    table = err.table()
    assert list(table) == [f"joint{j}_mrad" for j in range(1, 7)] + ["pose_mm", "path_mm", "trailing_mm"]
    assert table["joint2_mrad"] == pytest.approx(2.0)
    assert table["pose_mm"] == pytest.approx(err.pose_mean * 1e3)
    assert err.table("max")["pose_mm"] == pytest.approx(err.pose_max * 1e3)
    # pose error splits into a part normal to and a part along the motion
    assert np.all(err.pose <= err.path + err.trailing + 1e-12)


def test_bad_input(circle_joints):
    kin, _, _, q = circle_joints
    with pytest.raises(ShapeError, match=r"q_actual: expected shape \(\d+, 6\) like q_des"):
        pl.metrics.path_errors(kin, q, q[:-1])
    with pytest.raises(ShapeError, match="q_actual: expected 6 joints"):
        pl.metrics.path_errors(kin, q, q[:, :5])
    with pytest.raises(ValueError, match="statistic"):
        pl.metrics.path_errors(kin, q, q).table("median")
    q_copy = q.copy()
    pl.metrics.path_errors(kin, q, q + 1e-3)
    np.testing.assert_array_equal(q, q_copy)
