"""refine: eq. (1) re-estimated from runs of one path (the differences between runs)."""

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.identification import JointModels, refine
from pathlearn.sim import LinearPlant

#: joint 0 a short response, joint 1 one of 30 taps (a slow joint), both of unit static gain
G = [np.array([0.1, 0.3, 0.35, 0.2, 0.05]), np.diff(1.0 - np.exp(-np.arange(31) / 7.0)) / (1.0 - np.exp(-30 / 7.0))]
N_T = (3, 1)
NOISE, RESOLUTION = 2e-5, 1e-5


def _path(n=400):
    t = np.arange(n) * 0.008
    s = t / t[-1]
    ramp = 10 * s**3 - 15 * s**4 + 6 * s**5
    return np.stack([0.4 * ramp, -0.3 * ramp + 0.02 * np.sin(2 * np.pi * 2 * t) * np.sin(np.pi * s) ** 2], axis=1)


@pytest.fixture(scope="module")
def runs():
    """The path and four corrected versions of it (smooth random corrections, as learning makes)."""
    plant = LinearPlant(G, n_t=N_T, noise_std=NOISE, resolution=RESOLUTION, seed=2)
    rng = np.random.default_rng(0)
    q = _path()
    commands = [q]
    for _ in range(4):
        knots = rng.normal(0.0, 2e-3, (101, 2))
        commands.append(q + np.stack([np.interp(np.arange(400), np.arange(101) * 4, k) for k in knots.T], axis=1))
    return [plant.execute(c) for c in commands]


def _wrong_model():
    return JointModels(dt=0.008, command_dt=0.008, n_t=(2, 2), g=([0.5, 0.5], [0.2, 0.3, 0.3, 0.2]), g0=[0.0, 0.0], noise_std=[1e-4, 1e-4])


def test_a_wrong_model_refined_from_runs_finds_the_plant(runs):
    model = refine(_wrong_model(), [r.command for r in runs], [r.measured for r in runs], reference=0)
    assert model.n_t == N_T
    np.testing.assert_allclose(model.g[0][:5], G[0], atol=0.01)
    np.testing.assert_allclose(model.g[0][5:], 0.0, atol=0.01)
    # the slow joint: a longer impulse response than the search started with (2 x 4 taps, then doubled)
    assert model.n_g[1] >= 24
    # its taps one by one are within their noise; the step response (what learning inverts) is close
    np.testing.assert_allclose(np.cumsum(model.g[1])[:24], np.cumsum(G[1])[:24], atol=0.02)
    np.testing.assert_allclose(model.noise_std, np.sqrt(NOISE**2 + RESOLUTION**2 / 12), rtol=0.3)
    for sel, chosen in zip(model.selection, zip(model.n_t, model.n_g)):
        assert sel.chosen == chosen and sel.n_samples == 4 * 400


def test_prediction_of_a_held_out_run(runs):
    model = refine(_wrong_model(), [r.command for r in runs[:4]], [r.measured for r in runs[:4]], reference=0)
    held = runs[4]
    # differences to the reference run predicted to the noise of two runs
    change = model.predict(held.command - runs[0].command) - model.g0
    np.testing.assert_allclose(np.std(change - (held.measured - runs[0].measured), axis=0), np.sqrt(2) * np.sqrt(NOISE**2 + RESOLUTION**2 / 12), rtol=0.5)


def test_only_the_given_joints_change_and_inputs_stay(runs):
    model = _wrong_model()
    commands = [np.array(r.command) for r in runs]
    before = [c.copy() for c in commands]
    refined = refine(model, commands, [r.measured for r in runs], reference=2, joints=[1])
    assert refined.n_t[0] == model.n_t[0] and np.array_equal(refined.g[0], model.g[0]) and refined.noise_std[0] == model.noise_std[0]
    assert refined.n_t[1] == N_T[1] and refined.dt == model.dt and refined.joint_names == model.joint_names
    for c, b in zip(commands, before):
        np.testing.assert_array_equal(c, b)


def test_a_model_at_twice_the_command_period(runs):
    model = JointModels(dt=0.016, command_dt=0.008, n_t=(1, 0), g=([1.0], [1.0]), g0=[0.0, 0.0], noise_std=[1e-4, 1e-4])
    refined = refine(model, [r.command for r in runs], [r.measured for r in runs], reference=0)
    assert refined.dt == 0.016 and refined.stride == 2
    np.testing.assert_allclose([g.sum() for g in refined.g], 1.0, atol=0.02)


def test_bad_inputs(runs):
    c, m = [r.command for r in runs], [r.measured for r in runs]
    with pytest.raises(pl.ShapeError, match="commands: expected at least two runs of the path, got 1"):
        refine(_wrong_model(), c[:1], m[:1], reference=0)
    with pytest.raises(pl.ShapeError, match="measured: expected 5 runs like commands, got 4"):
        refine(_wrong_model(), c, m[:4], reference=0)
    with pytest.raises(pl.ShapeError, match=r"commands\[1\], measured\[1\]: expected shape \(400, 2\)"):
        refine(_wrong_model(), [c[0], c[1][:300]], [m[0], m[1][:300]], reference=0)
    with pytest.raises(ValueError, match="reference: expected a run index below 5, got 5"):
        refine(_wrong_model(), c, m, reference=5)
    with pytest.raises(ValueError, match="joints: expected joints below 2"):
        refine(_wrong_model(), c, m, reference=0, joints=[2])
    with pytest.raises(pl.ExcitationError, match="joint 0 changed by a constant in every run"):
        refine(_wrong_model(), [c[0], c[0] + 1e-3], m[:2], reference=0)
    with pytest.raises(TypeError, match="model: expected JointModels"):
        refine("model", c, m, reference=0)
