from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

import pathlearn as pl
from pathlearn import metrics
from pathlearn.errors import PeriodError, ShapeError

HOME = pl.kinematics.MANUTEC_R3_HOME
R3 = pl.kinematics.manutec_r3_kinematics()


def _reference_path_errors(kinematics, q_des, q_actual, window, refine):
    """The definition written out densely (the former implementation, O(N window refine)):
    scipy's spline through q_des at refine points per sample, mapped to the TCP, and every
    segment within window samples of k searched at once."""
    n = q_des.shape[0]
    p_des, p_act = kinematics.position(q_des), kinematics.position(q_actual)
    curve = kinematics.position(CubicSpline(np.arange(n), q_des, axis=0)(np.arange((n - 1) * refine + 1) / refine))
    seg = np.clip(np.arange(n)[:, None] * refine + np.arange(-window * refine, window * refine + 1), 0, (n - 1) * refine - 1)
    a, ab = curve[seg], curve[seg + 1] - curve[seg]
    x = p_act[:, None, :]
    t = np.clip(np.einsum("bwi,bwi->bw", x - a, ab) / np.maximum(np.einsum("bwi,bwi->bw", ab, ab), 1e-300), 0.0, 1.0)
    foot = a + t[..., None] * ab
    d = np.linalg.norm(x - foot, axis=2)
    best = np.argmin(d, axis=1)
    rows = np.arange(n)
    return d[rows, best], np.linalg.norm(p_des - foot[rows, best], axis=1), np.linalg.norm(p_act - p_des, axis=1)


class PolarArm:
    """A two-joint 'arm' whose TCP is at radius q[1] and angle q[0] in the xy plane."""

    @staticmethod
    def position(q):
        q = np.asarray(q)
        return np.stack([q[:, 1] * np.cos(q[:, 0]), q[:, 1] * np.sin(q[:, 0]), np.zeros(len(q))], axis=1)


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


def test_polar_arm_hand_cases():
    # joint angles linear in time: the spline is exact, the curve's vertices lie on the circle
    k = np.arange(200)
    q = np.column_stack([0.02 * k, np.full(200, 0.3)])
    lag = 5
    lagged = np.column_stack([0.02 * np.maximum(k - lag, 0), np.full(200, 0.3)])
    err = pl.metrics.path_errors(PolarArm(), q, lagged, window=8, refine=4)
    np.testing.assert_allclose(err.path, 0.0, atol=1e-15)  # on a vertex of the curve
    np.testing.assert_allclose(err.trailing[lag:], 2 * 0.3 * np.sin(lag * 0.02 / 2), rtol=1e-12)  # the chord
    np.testing.assert_allclose(err.trailing, err.pose, rtol=1e-12, atol=1e-15)
    wider = q + [0.0, 1e-3]
    err = pl.metrics.path_errors(PolarArm(), q, wider, window=8, refine=4)
    np.testing.assert_allclose(err.path, 1e-3, rtol=1e-9)  # outside the circle, nearest to the vertex at its angle
    np.testing.assert_allclose(err.trailing, 0.0, atol=1e-15)
    np.testing.assert_allclose(err.joint, np.tile([0.0, 1e-3], (200, 1)), atol=1e-15)


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 50, 2000])
def test_spline_is_scipys_not_a_knot_spline(n, rng):
    y = rng.standard_normal((n, 6))
    refine = 5
    points = metrics._spline_points(y, metrics._spline_curvatures(y), 0, (n - 1) * refine + 1, refine)
    np.testing.assert_allclose(points, CubicSpline(np.arange(n), y, axis=0)(np.arange((n - 1) * refine + 1) / refine), atol=1e-12)
    np.testing.assert_array_equal(points[::refine], y)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(2, 60),
    window=st.integers(1, 6),
    refine=st.integers(1, 6),
    block=st.integers(1, 70),
    lag=st.integers(0, 8),
    noise=st.sampled_from([0.0, 1e-4, 1e-2, 0.1]),
    seed=st.integers(0, 2**32 - 1),
)
def test_matches_the_dense_reference(n, window, refine, block, lag, noise, seed):
    rng = np.random.default_rng(seed)
    q = HOME + np.cumsum(rng.normal(0.0, 0.03, (n, 6)), axis=0)
    q_act = np.vstack([np.repeat(q[:1], lag, axis=0), q[: n - lag]])[:n] + rng.normal(0.0, noise, (n, 6))
    with mock.patch.object(metrics, "_BLOCK", block):
        err = pl.metrics.path_errors(R3, q, q_act, window=window, refine=refine)
    path, trailing, pose = _reference_path_errors(R3, q, q_act, window, refine)
    np.testing.assert_allclose(err.path, path, rtol=0, atol=1e-9)
    np.testing.assert_allclose(err.trailing, trailing, rtol=0, atol=1e-9)
    np.testing.assert_allclose(err.pose, pose, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(err.joint, np.abs(q - q_act))


def test_matches_the_dense_reference_on_a_lagging_circle(circle_joints, rng):
    kin, _, _, q = circle_joints
    q_act = np.vstack([np.repeat(q[:1], 10, axis=0), q[:-10]]) + rng.normal(0.0, 1e-4, q.shape)
    err = pl.metrics.path_errors(kin, q, q_act)
    path, trailing, _ = _reference_path_errors(kin, q, q_act, 64, 8)
    np.testing.assert_allclose(err.path, path, rtol=0, atol=1e-9)
    np.testing.assert_allclose(err.trailing, trailing, rtol=0, atol=1e-9)


def test_series_at_different_periods_are_refused(circle_joints):
    kin, _, _, q = circle_joints
    with pytest.raises(PeriodError, match="q_actual: sampled every 0.004 s, but q_des.dt is 0.008 s"):
        pl.metrics.path_errors(kin, pl.TimeSeries(q, dt=0.008), pl.TimeSeries(q, dt=0.004))
    same = pl.metrics.path_errors(kin, pl.TimeSeries(q, dt=0.008), pl.TimeSeries(q + 1e-3, dt=0.008))
    np.testing.assert_array_equal(same.pose, pl.metrics.path_errors(kin, q, q + 1e-3).pose)
