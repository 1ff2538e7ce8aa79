"""retime: the same path at another speed, at its own period."""

import numpy as np
import pytest

import pathlearn as pl


@pytest.fixture
def circle():
    return pl.paths.circle((1.0, 0.0, 1.0), 0.1, 0.375, orientation="upside")


def _rates(q, dt):
    q = np.asarray(q)
    return np.max(np.abs(np.diff(q, axis=0)), axis=0) / dt, np.max(np.abs(np.diff(q, 2, axis=0)), axis=0) / dt**2


def test_joints_at_half_speed_pass_through_the_same_samples():
    t = np.arange(201) * 0.008
    q = pl.TimeSeries(np.stack([np.sin(np.pi * t / t[-1]) ** 2, 0.3 * np.sin(2 * np.pi * t / t[-1]) ** 3], axis=1), 0.008)
    slow = pl.paths.retime(q, 0.5)
    assert isinstance(slow, pl.TimeSeries) and slow.dt == 0.008 and slow.shape == (401, 2)
    np.testing.assert_allclose(slow[::2], q, atol=1e-12)  # every other sample is one of the path's
    (v, a), (v2, a2) = _rates(q, 0.008), _rates(slow, 0.008)
    np.testing.assert_allclose(v2, 0.5 * v, rtol=0.02)
    np.testing.assert_allclose(a2, 0.25 * a, rtol=0.05)


def test_a_cartesian_path_keeps_its_geometry(circle):
    slow = pl.paths.retime(circle, 0.8)
    assert isinstance(slow, pl.paths.Path) and slow.dt == circle.dt and slow.name == circle.name
    assert slow.n_samples == int(np.ceil((circle.n_samples - 1) / 0.8)) + 1
    assert slow.duration == pytest.approx(circle.duration / 0.8, abs=circle.dt)
    np.testing.assert_allclose(slow.position[[0, -1]], circle.position[[0, -1]], atol=1e-12)
    np.testing.assert_allclose(slow.length, circle.length, rtol=1e-4)
    assert np.max(slow.speed) == pytest.approx(0.8 * np.max(circle.speed), rel=0.01)
    np.testing.assert_allclose(slow.rotation[0], circle.rotation[0], atol=1e-12)


def test_scale_one_is_the_path_and_faster_is_shorter(circle):
    same = pl.paths.retime(circle, 1.0)
    np.testing.assert_allclose(same.position, circle.position, atol=1e-12)
    assert pl.paths.retime(circle, 2.0).n_samples == int(np.ceil((circle.n_samples - 1) / 2)) + 1


def test_bad_arguments(circle):
    with pytest.raises(ValueError, match="x: expected a Path or a TimeSeries carrying its period, got a bare array"):
        pl.paths.retime(np.zeros((10, 2)), 0.5)
    for bad in (0.0, -1.0, np.nan, "0.5"):
        with pytest.raises(ValueError, match="speed_scale"):
            pl.paths.retime(circle, bad)
