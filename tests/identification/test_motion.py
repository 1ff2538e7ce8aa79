import numpy as np
import pytest

import pathlearn as pl
from pathlearn.identification.motion import SWEEP
from pathlearn.sim import LinearPlant


def _plant(**kwargs):
    return LinearPlant([[0.5, 0.5], [1.0]], n_t=1, resolution=1e-5, **kwargs)


def test_motion_is_slow_sweep_plus_excitation_inside_limits():
    plant = _plant()
    u = pl.training_motion(plant)
    assert u.shape == (200, 2)
    plant.limits.check(u, plant.dt)
    q0 = 0.5 * (plant.limits.position_min + plant.limits.position_max)
    np.testing.assert_array_equal(u[0], q0)
    np.testing.assert_array_equal(u[-1], q0)
    np.testing.assert_allclose(u[1] - u[0], 0.0, atol=2e-5)  # starts and ends (nearly) at rest
    np.testing.assert_allclose(u[-1] - u[-2], 0.0, atol=2e-5)
    deviation = u - q0
    assert 0.9 * SWEEP < np.max(np.abs(deviation)) < SWEEP + 1e-3
    excitation = deviation - np.convolve(deviation[:, 0], np.ones(9) / 9, mode="same")[:, None]
    assert np.std(excitation[30:-30]) > 10 * 1e-5  # many counts of the resolution


def test_motion_is_seeded():
    plant = _plant()
    np.testing.assert_array_equal(pl.training_motion(plant, seed=3), pl.training_motion(plant, seed=3))
    assert not np.array_equal(pl.training_motion(plant, seed=3), pl.training_motion(plant, seed=4))


def test_multiple_period_interpolates_between_knots():
    plant = _plant()
    u = pl.training_motion(plant, n_samples=100, period=0.024, q0=[0.1, -0.2])
    assert u.shape == (298, 2) and u[::3].shape == (100, 2)
    curvature = np.abs(np.diff(u, n=2, axis=0))  # row k is centred on sample k + 1
    between, at_knots = curvature[np.arange(curvature.shape[0]) % 3 != 2], curvature[2::3]
    assert between.max() < 1e-4 < at_knots.max()  # the excitation is linear between the knots


def test_home_is_the_default_centre():
    plant = _plant()
    plant.home = np.array([0.4, -0.3])
    u = pl.training_motion(plant)
    np.testing.assert_array_equal(u[0], plant.home)


def test_tight_limits_shrink_the_default_excitation():
    limits = pl.JointLimits([-1.0, -1.0], [1.0, 1.0], [2.0, 2.0], [20.0, 20.0])
    plant = LinearPlant([[1.0], [1.0]], n_t=0, resolution=1e-6, limits=limits)
    u = pl.training_motion(plant)
    acc = np.abs(np.diff(u, n=2, axis=0)) / plant.dt**2
    assert np.max(acc) <= 0.9 * 20.0 + 1e-9


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"amplitude": 0.2}, pl.LimitError, "amplitude: joint [01]: an excitation of 0.2 rad leaves the robot's limits"),
        ({"amplitude": -1e-3}, ValueError, "amplitude: expected positive values"),
        ({"q0": [np.pi, 0.0]}, pl.LimitError, "q0: joint 0"),
        ({"q0": [0.0]}, pl.ShapeError, "q0: expected 2 values"),
        ({"period": 0.01}, ValueError, "period: expected a positive integer multiple of dt"),
        ({"n_samples": 3}, ValueError, "n_samples: expected an integer >= 8"),
    ],
)
def test_bad_arguments(kwargs, error, match):
    with pytest.raises(error, match=match):
        pl.training_motion(_plant(), **kwargs)


def test_limits_too_tight_to_excite():
    limits = pl.JointLimits([-1.0], [1.0], [1.0], [0.01])
    plant = LinearPlant([[1.0]], n_t=0, resolution=1e-4, limits=limits)
    with pytest.raises(pl.ExcitationError, match="cannot be excited by more than"):
        pl.training_motion(plant)
