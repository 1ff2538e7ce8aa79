import json
import warnings

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.identification import JointModels, Selection
from pathlearn.identification.identify import PERIOD_TAPS
from pathlearn.sim import LinearPlant

G = [np.array([0.1, 0.3, 0.35, 0.2, 0.05]), np.array([0.5, 0.3, 0.2]), np.array([0.05, 0.15, 0.25, 0.22, 0.15, 0.1, 0.05, 0.03])]
N_T = (3, 1, 0)
#: Stated accuracy: 20 µrad measurement noise plus 10 µrad quantization, 0.5 mrad excitation,
#: 200 samples: dead times within one sample (20 seeds measured: exact on 19; on seed 7, the
#: fixture's, joint 1 takes n_t = 0 with a leading tap of 0.006), every tap within 0.015 of the
#: true response at its delay (worst 0.009).
NOISE, RESOLUTION, TAP_TOL = 2e-5, 1e-5, 0.015


@pytest.fixture(scope="module")
def fir_run():
    plant = LinearPlant(G, n_t=N_T, noise_std=NOISE, resolution=RESOLUTION, seed=7)
    return plant.execute(pl.training_motion(plant, seed=7))


@pytest.fixture(scope="module")
def fir_model(fir_run):
    return pl.identify(fir_run.command, fir_run.measured, dt=fir_run.dt)


def _at_delay(n_t: int, g: np.ndarray, size: int) -> np.ndarray:
    """The impulse response on the axis of delays 1 .. size: zeros for the dead time, then ``g``."""
    out = np.zeros(size)
    out[n_t : n_t + g.size] = g[: size - n_t]
    return out


def test_dead_times_within_one_sample_and_taps_within_tolerance(fir_model):
    assert np.all(np.abs(np.array(fir_model.n_t) - N_T) <= 1) and fir_model.n_t[0] == N_T[0] and fir_model.n_t[2] == N_T[2]
    for j, g in enumerate(G):
        size = max(N_T[j] + g.size, fir_model.n_t[j] + fir_model.g[j].size)
        np.testing.assert_allclose(_at_delay(fir_model.n_t[j], fir_model.g[j], size), _at_delay(N_T[j], g, size), atol=TAP_TOL)
    np.testing.assert_allclose(fir_model.noise_std, np.sqrt(NOISE**2 + RESOLUTION**2 / 12), rtol=0.2)
    np.testing.assert_allclose(fir_model.g0, 0.0, atol=1e-3)
    assert fir_model.dt == fir_model.command_dt == 0.008 and fir_model.stride == 1


def test_selection_is_recorded(fir_model):
    for sel, n_t, n_g in zip(fir_model.selection, fir_model.n_t, fir_model.n_g):
        assert isinstance(sel, Selection)
        assert sel.chosen == (n_t, n_g)
        # n_g searched as far as the 200 samples support: n_t + n_g up to half of them
        assert sel.n_t_candidates == tuple(range(11)) and sel.n_g_candidates == tuple(range(1, 91))
        assert sel.criterion.shape == (11, 90) and not sel.criterion.flags.writeable
        assert sel.describe().startswith(f"n_t = {n_t} (BIC over 0..10), n_g = {n_g} (BIC over 1..90)")
        assert 1 < sel.condition < 1e4


def test_recursive_estimate_agrees_with_batch_least_squares(fir_run, fir_model):
    u, y = fir_run.command, fir_run.measured
    for j in range(3):
        n_t, n_g = fir_model.n_t[j], fir_model.n_g[j]
        rows = np.arange(u.shape[0])  # every sample, the commands before the first held at it (rest)
        phi = np.column_stack([np.ones(rows.size)] + [u[np.maximum(rows - n_t - i, 0), j] for i in range(1, n_g + 1)])
        batch = np.linalg.lstsq(phi, y[rows, j], rcond=None)[0]
        # the Kalman filter lets g0 and the taps drift slowly (the paper's g0(k)); that moves the taps
        # by well under their standard error (about 3e-3 here)
        np.testing.assert_allclose(fir_model.g[j], batch[1:], atol=1.5e-3)


def test_criterion_equals_least_squares_of_every_candidate(fir_run, fir_model):
    # the nested residuals from one triangular factor per dead time against a plain least-squares
    # fit of each candidate on every sample (commands before the first held at it)
    u, y = np.asarray(fir_run.command)[:, 0], np.asarray(fir_run.measured)[:, 0]
    sel = fir_model.selection[0]
    n = u.size
    rows = np.arange(n)
    for n_t in (0, 3, 10):
        for n_g in (1, 5, 40, max(sel.n_g_candidates)):
            phi = np.column_stack([np.ones(n)] + [u[np.maximum(rows - n_t - i, 0)] for i in range(1, n_g + 1)])
            rss = np.sum((y - phi @ np.linalg.lstsq(phi, y, rcond=None)[0]) ** 2)
            expected = n * np.log(rss / n) + (n_g + 1) * np.log(n)
            np.testing.assert_allclose(sel.criterion[sel.n_t_candidates.index(n_t), sel.n_g_candidates.index(n_g)], expected, rtol=1e-9)


def test_given_orders_are_used(fir_run):
    model = pl.identify(fir_run.command, fir_run.measured, dt=fir_run.dt, n_t=1, n_g=4)
    assert model.n_t == (1, 1, 1) and model.n_g == (4, 4, 4)
    assert model.selection[0].describe() == "n_t = 1 (given), n_g = 4 (given)"


def test_identification_at_a_multiple_period():
    plant = LinearPlant(G[:2], n_t=[3, 1], noise_std=NOISE, resolution=RESOLUTION, seed=3)
    run = plant.execute(pl.training_motion(plant, period=0.016, seed=3))
    model = pl.identify(run.command, run.measured, dt=run.dt, period=0.016)
    assert model.dt == 0.016 and model.command_dt == 0.008 and model.stride == 2
    # commands are linear between the 16 ms knots, so a dead time of 3 (1) command periods is first
    # seen at 16 ms sample 2 (1): n_t = 1 (0) at the model period
    assert model.n_t == (1, 0)
    np.testing.assert_allclose([g.sum() for g in model.g], 1.0, atol=0.02)


def test_prediction_reproduces_the_measurements(fir_run, fir_model):
    y_hat = fir_model.predict(fir_run.command)
    assert np.std(y_hat - fir_run.measured) < 1.3 * np.sqrt(NOISE**2 + RESOLUTION**2 / 12)


def test_predict_matches_eq1_by_hand():
    model = JointModels(dt=0.01, command_dt=0.01, n_t=(1,), g=(np.array([0.5, 0.25]),), g0=[0.1], noise_std=[0.0])
    u = np.array([[1.0], [2.0], [4.0], [8.0], [16.0]])
    # y(k) = 0.1 + 0.5 u(k - 2) + 0.25 u(k - 3), u before the start = u(0)
    expected = 0.1 + 0.5 * u[[0, 0, 0, 1, 2], 0] + 0.25 * u[[0, 0, 0, 0, 1], 0]
    np.testing.assert_allclose(model.predict(u)[:, 0], expected)


def test_dead_time_at_the_top_of_its_search_is_flagged():
    plant = LinearPlant([[0.3, 0.4, 0.3]], n_t=5, noise_std=NOISE, resolution=RESOLUTION, seed=1)
    run = plant.execute(pl.training_motion(plant, seed=1))
    with pytest.warns(UserWarning, match=r"joints \[0\] chose n_t = 3, the top of the search: their dead times may be longer"):
        model = pl.identify(run.command, run.measured, max_n_t=3)
    assert model.selection[0].n_t_at_bound and "top of the n_t range" in model.selection[0].describe()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # searched far enough: the true dead time, no warning
        assert pl.identify(run.command, run.measured, max_n_t=8).n_t == (5,)


def test_truncated_impulse_response_is_flagged():
    plant = LinearPlant.second_order([20.0], [1.0], n_t=2, noise_std=NOISE, resolution=RESOLUTION, seed=1)
    run = plant.execute(pl.training_motion(plant, seed=1))
    with pytest.warns(UserWarning, match=r"joints \[0\] chose n_g = 12, the top of the search"):
        model = pl.identify(run.command, run.measured, dt=run.dt, max_n_g=12)
    assert model.selection[0].at_bound and "top of the n_g range" in model.selection[0].describe()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pl.identify(run.command, run.measured, dt=run.dt, n_g=12)  # given, not searched: no warning


def test_save_load_round_trip_is_exact(tmp_path, fir_model):
    path = fir_model.save(tmp_path / "model")
    assert path.suffix == ".npz"
    loaded = JointModels.load(path)
    for name in ("dt", "command_dt", "n_t", "joint_names", "n_g"):
        assert getattr(loaded, name) == getattr(fir_model, name)
    for a, b in zip(loaded.g, fir_model.g):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(loaded.g0, fir_model.g0)
    np.testing.assert_array_equal(loaded.noise_std, fir_model.noise_std)
    for a, b in zip(loaded.selection, fir_model.selection):
        assert (a.n_t_candidates, a.n_g_candidates, a.n_samples, a.condition) == (b.n_t_candidates, b.n_g_candidates, b.n_samples, b.condition)
        np.testing.assert_array_equal(a.criterion, b.criterion)
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["metadata"]))
    assert meta["format_version"] == 1 and meta["units"]["g0"] == "rad" and meta["units"]["dt"] == "s"


def test_hand_written_model_round_trip(tmp_path):
    model = JointModels(
        dt=0.016, command_dt=0.008, n_t=(2, 0), g=(np.array([0.4, 0.6]), np.array([1.0])), g0=[1e-3, 0.0], noise_std=[1e-5, 2e-5], joint_names=("a1", "a2")
    )
    loaded = JointModels.load(model.save(tmp_path / "hand.npz"))
    assert loaded.selection == () and loaded.joint_names == ("a1", "a2") and loaded.stride == 2
    np.testing.assert_array_equal(loaded.g[0], model.g[0])


def test_model_arrays_are_read_only(fir_model):
    for arr in (*fir_model.g, fir_model.g0, fir_model.noise_std):
        with pytest.raises(ValueError):
            arr[0] = 1.0
    with pytest.raises(AttributeError):
        fir_model.dt = 1.0


def test_load_refuses_other_files(tmp_path):
    path = tmp_path / "other.npz"
    np.savez(path, metadata=np.array(json.dumps({"format": "something", "format_version": 1})))
    with pytest.raises(pl.FormatError, match=r"other.npz: expected a pathlearn.JointModels file of format version 1, got \('something', 1\)"):
        JointModels.load(path)


def _smooth(n=200, n_joints=2):
    t = np.arange(n) * 0.008
    return 0.05 * np.sin(2 * np.pi * t / 1.6)[:, None] * np.ones(n_joints)


@pytest.mark.parametrize(
    "u, y, kwargs, error, match",
    [
        (np.full((200, 2), np.nan), np.zeros((200, 2)), {}, pl.NonFiniteError, "u: sample 0, joint 0"),
        (np.zeros((200, 2)), np.zeros((199, 2)), {}, pl.ShapeError, "y: expected 200 samples like u"),
        (np.zeros((200, 2)), np.zeros((200, 3)), {}, pl.ShapeError, "y: expected 2 joints"),
        (np.zeros(200), np.zeros(200), {}, pl.ShapeError, "u: expected a 2-D array"),
        (_smooth(20), _smooth(20), {}, pl.ShapeError, "too few samples for the model order.*at least 22"),
        (_smooth(60), _smooth(60), {"max_n_g": 20}, pl.ShapeError, "too few samples for the model order.*at least 72"),
        (_smooth(), _smooth(), {}, pl.ExcitationError, "excitation is missing"),
        (np.full((200, 2), 0.3), np.full((200, 2), 0.3), {}, pl.ExcitationError, "constant 0.3 rad: excitation is missing"),
        (_smooth(), _smooth(), {"period": 0.012}, ValueError, "period: expected a positive integer multiple of dt"),
        (_smooth(), _smooth(), {"dt": -0.008}, ValueError, "dt: expected a finite number > 0"),
        (_smooth(), _smooth(), {"n_g": 0}, ValueError, "n_g: expected an integer >= 1"),
        (_smooth(), _smooth(), {"n_t": 1.5}, ValueError, "n_t: expected an integer >= 0"),
    ],
)
def test_bad_input(u, y, kwargs, error, match):
    u0, y0 = u.copy(), y.copy()
    with pytest.raises(error, match=match):
        pl.identify(u, y, **{"dt": 0.008, **kwargs})
    np.testing.assert_array_equal(u, u0)
    np.testing.assert_array_equal(y, y0)


def test_measurements_that_never_move_are_refused():
    plant = LinearPlant([[1.0], [1.0]], n_t=0, seed=0)
    u = pl.training_motion(plant, seed=0)
    with pytest.raises(pl.ExcitationError, match="y: joint 1 never moved"):
        pl.identify(u, np.column_stack([u[:, 0], np.full(u.shape[0], 0.2)]), dt=0.008)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"n_t": (1, 2), "g": (np.ones(2),)}, pl.ShapeError, "g: expected 2 impulse responses"),
        ({"dt": 0.012}, ValueError, "dt: expected a positive integer multiple"),
        ({"noise_std": [-1.0]}, ValueError, "noise_std: expected values >= 0"),
        ({"g": (np.array([]),)}, pl.ShapeError, "g\\[0\\]: expected at least one tap"),
        ({"joint_names": ("a", "b")}, pl.ShapeError, "joint_names: expected 1 names"),
    ],
)
def test_bad_model(kwargs, error, match):
    args = {"dt": 0.008, "command_dt": 0.008, "n_t": (1,), "g": (np.ones(2),), "g0": [0.0], "noise_std": [0.0], **kwargs}
    with pytest.raises(error, match=match):
        JointModels(**args)


@pytest.mark.parametrize("seed", [0, 3])
def test_the_default_period_on_the_papers_experiment_is_the_tuned_one(seed):
    # the paper's experiment: 8 ms commands, the excitation drawn at 16 ms; at 8 ms four joints
    # need more than PERIOD_TAPS = 20 taps, so identify goes to 16 ms by itself
    robot = pl.sim.ManutecR3(seed=seed)
    run = robot.execute(pl.training_motion(robot, period=0.016, seed=seed))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        default = pl.identify(run.command, run.measured, dt=run.dt)
    tuned = pl.identify(run.command, run.measured, dt=run.dt, period=0.016)
    assert default.dt == 0.016 and default.n_t == tuned.n_t and default.n_g == tuned.n_g
    for a, b in zip(default.g, tuned.g):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(default.noise_std, tuned.noise_std)
    # the dead times found are within one sample of the simulator's (16 and 24 ms: 1 and 1.5 samples)
    assert np.all(np.abs(np.array(default.n_t) - robot.parameters.dead_time / default.dt) <= 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # at 8 ms, on purpose: not truncated (the search is not capped), longer
        at_dt = pl.identify(run.command, run.measured, dt=run.dt, period=run.dt)
    assert at_dt.dt == run.dt and sum(n > PERIOD_TAPS for n in at_dt.n_g) == 4


def test_the_default_period_is_dt_when_every_response_fits_or_n_g_is_given(fir_run):
    assert pl.identify(fir_run.command, fir_run.measured, dt=fir_run.dt).stride == 1
    plant = LinearPlant.second_order([40.0], [0.7], n_t=3, noise_std=NOISE, resolution=RESOLUTION, seed=1)
    run = plant.execute(pl.training_motion(plant, n_samples=400, seed=1))
    assert pl.identify(run.command, run.measured, dt=run.dt, n_g=12).stride == 1


def test_a_slow_plant_is_identified_at_a_longer_period_with_its_dead_time():
    plant = LinearPlant.second_order([40.0], [0.7], n_t=3, noise_std=NOISE, resolution=RESOLUTION, seed=1)
    run = plant.execute(pl.training_motion(plant, n_samples=400, seed=1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model = pl.identify(run.command, run.measured, dt=run.dt)
    assert model.stride == 2 and not model.selection[0].at_bound
    # first reaction 4 commands (2 model samples) after the command: n_t + 1 = 2, within one sample
    assert abs((model.n_t[0] + 1) * model.stride - (3 + 1)) <= model.stride
    np.testing.assert_allclose(model.g[0].sum(), 1.0, atol=0.02)


def _response(n_t: int, g: np.ndarray, dt: float, freq: float) -> complex:
    """Frequency response at ``freq`` Hz of the taps ``g`` behind the dead time ``n_t`` at period ``dt``."""
    z = np.exp(2j * np.pi * freq * dt)
    return complex(np.sum(g * z ** -(n_t + np.arange(1, g.size + 1))))


def test_a_lightly_damped_joint_gets_the_taps_its_response_needs():
    # 12 rad/s, damping 0.2: the impulse response decays as exp(-2.4 t), 1 % after 1.9 s = 120
    # samples at 16 ms; the 200 samples at 16 ms support about 85 taps (10 seeds: 81-90), and the
    # model's frequency response is then right to within 1 % up to 1 Hz, 4 % at 1.5 Hz and 9 % at
    # 2 Hz (the worst of the 10 seeds); capped at 20 taps (the former default) BIC takes 15-17 of
    # them, below the top and so without a warning, and the response is off by 8 %, 30 % and 70 %
    plant = LinearPlant.second_order([12.0], [0.2], n_t=3, noise_std=NOISE, resolution=RESOLUTION, seed=0)
    run = plant.execute(pl.training_motion(plant, period=0.016, seed=0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model = pl.identify(run.command, run.measured, dt=run.dt, period=0.016)
        capped = pl.identify(run.command, run.measured, dt=run.dt, period=0.016, max_n_g=20)
    true = plant.impulse_response(4000)[0]  # at 8 ms, decayed to 1e-16

    def error(m, freq):
        return abs(_response(m.n_t[0], m.g[0], m.dt, freq) / _response(plant.n_t[0], true, plant.dt, freq) - 1.0)

    assert model.n_g[0] > 60 and not model.selection[0].at_bound
    # first reaction 4 commands (2.5 model samples with the hold's half) after the command: within one sample
    assert abs(model.n_t[0] + 1 - 2.5) <= 1.0
    for freq, tolerance, truncated in ((0.5, 0.002, 0.0), (1.0, 0.01, 0.05), (1.5, 0.05, 0.25), (2.0, 0.12, 0.6)):
        assert error(model, freq) <= tolerance and error(capped, freq) >= truncated, freq
