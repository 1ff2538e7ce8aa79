import numpy as np
import pytest
from scipy import signal

import pathlearn as pl
from pathlearn.sim import LinearPlant

G = [[0.2, 0.5, 0.3], [0.6, 0.4]]


def _steps(n=60, n_joints=2, seed=0):
    rng = np.random.default_rng(seed)
    return 0.3 + np.cumsum(rng.normal(0, 1e-3, (n, n_joints)), axis=0)


def test_fir_plant_follows_eq1_exactly_from_rest():
    plant = LinearPlant(G, n_t=[2, 0])
    u = _steps()
    run = plant.execute(u)
    for j, (g, n_t) in enumerate(zip(G, (2, 0))):
        for k in range(u.shape[0]):
            # y(k + n_t + 1) = sum_i g_i u(k - i + 1), commands before the start equal u[0]
            if k + n_t + 1 < u.shape[0]:
                expected = sum(gi * u[max(k - i + 1, 0), j] for i, gi in enumerate(g, start=1))
                assert run.true[k + n_t + 1, j] == pytest.approx(expected, abs=1e-15)
        assert np.all(run.true[: n_t + 1, j] == u[0, j])
    np.testing.assert_array_equal(run.measured, run.true)  # no noise, no quantization
    assert run.dt == plant.dt and isinstance(plant, pl.PositionControlledRobot)


def test_second_order_lag_has_unit_gain_dead_time_and_known_taps():
    plant = LinearPlant.second_order([40.0, 20.0], [0.7, 1.0], n_t=[2, 3])
    np.testing.assert_allclose(plant.static_gain, 1.0, rtol=1e-12)
    u = np.zeros((400, 2))
    u[1:] = 0.05  # a step at k = 1
    run = plant.execute(u)
    assert np.all(run.true[: 1 + 2 + 1, 0] == 0.0) and run.true[1 + 2 + 1, 0] > 0  # first reaction at k + n_t + 1
    assert np.all(run.true[: 1 + 3 + 1, 1] == 0.0) and run.true[1 + 3 + 1, 1] > 0
    np.testing.assert_allclose(run.true[-1], 0.05, rtol=1e-6)
    taps = plant.impulse_response(20)
    b, a = signal.cont2discrete(([40.0**2], [1.0, 2 * 0.7 * 40.0, 40.0**2]), 0.008, method="zoh")[:2]
    pulse = np.zeros(21)
    pulse[0] = 1.0
    np.testing.assert_allclose(taps[0], signal.lfilter(np.ravel(b), a, pulse)[1:], atol=1e-12)  # ZOH delay = the "+1"


def test_noise_is_seeded_and_measurements_quantized():
    u = _steps(500)
    a = LinearPlant(G, n_t=1, noise_std=2e-5, resolution=1e-5, seed=4)
    b = LinearPlant(G, n_t=1, noise_std=2e-5, resolution=1e-5, seed=4)
    ra, rb = a.execute(u), b.execute(u)
    np.testing.assert_array_equal(ra.measured, rb.measured)
    assert not np.array_equal(ra.measured, a.execute(u).measured)  # fresh noise every run
    np.testing.assert_allclose(ra.measured / 1e-5, np.round(ra.measured / 1e-5), atol=1e-6)
    assert np.std(ra.measured - ra.true) == pytest.approx(np.sqrt(2e-5**2 + 1e-10 / 12), rel=0.15)


def test_limits_are_enforced_before_running():
    plant = LinearPlant(G, n_t=1)
    u = _steps()
    u[10, 0] += 1.0  # a jump of 1 rad in 8 ms
    before = u.copy()
    with pytest.raises(pl.LimitError, match="speed"):
        plant.execute(u)
    np.testing.assert_array_equal(u, before)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"b": G, "a": [[1.0, -1.2], [1.0]]}, ValueError, "not asymptotically stable"),
        ({"b": G, "a": [[0.0, 1.0], [1.0]]}, ValueError, "leading coefficient"),
        ({"b": np.array([0.2, 0.8])}, pl.ShapeError, "one 1-D coefficient array per joint"),
        ({"b": G, "n_t": [1, 2, 3]}, pl.ShapeError, "n_t: expected 2 values"),
        ({"b": G, "n_t": -1}, ValueError, "n_t"),
        ({"b": G, "resolution": -1e-5}, ValueError, "resolution"),
        ({"b": G, "noise_std": [np.nan, 0.0]}, pl.NonFiniteError, "noise_std"),
        ({"b": G, "dt": 0.0}, ValueError, "dt"),
        ({"b": G, "limits": "generous"}, pl.ShapeError, "limits"),
    ],
)
def test_bad_construction(kwargs, error, match):
    with pytest.raises(error, match=match):
        LinearPlant(**kwargs)


def test_execute_rejects_bad_commands():
    plant = LinearPlant(G, n_t=1)
    with pytest.raises(pl.ShapeError, match="expected 2 joints"):
        plant.execute(np.zeros((10, 3)))
    with pytest.raises(pl.NonFiniteError, match="sample 3, joint 1"):
        u = np.zeros((10, 2))
        u[3, 1] = np.inf
        plant.execute(u)
