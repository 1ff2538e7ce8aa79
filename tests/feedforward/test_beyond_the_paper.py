"""prior="model" (the model's preview inverse) and the reversal taps of Feedforward."""

import json
from types import SimpleNamespace

import numpy as np
import pytest
from chunked_stream import streamed
from hypothesis import given, settings
from hypothesis import strategies as st

import pathlearn as pl
from pathlearn.feedforward import Feedforward, model_bandwidth, preview_inverse
from pathlearn.feedforward.filter import _MODEL_ERROR_FACTOR, _N_FREQ, _RIDGE
from pathlearn.identification import JointModels

DT = 0.008


def _model(g, n_t, stride=2):
    n = len(n_t)
    return JointModels(dt=stride * DT, command_dt=DT, n_t=tuple(n_t), g=tuple(np.asarray(x, float) for x in g), g0=np.zeros(n), noise_std=np.zeros(n))


def _path(n=300, n_joints=2, seed=0, rest=30):
    rng = np.random.default_rng(seed)
    t = np.arange(n - 2 * rest) * DT
    w = np.zeros((n, n_joints))
    for j in range(n_joints):
        w[rest : n - rest, j] = 0.3 * np.sin(2 * np.pi * rng.uniform(0.3, 1.5) * t + rng.uniform(0, 6)) * np.sin(np.pi * t / t[-1]) ** 2
    return w


@settings(max_examples=25, deadline=None)
@given(n_t=st.integers(0, 4), n_w=st.integers(1, 9))
def test_preview_inverse_of_a_pure_dead_time_inverts_it_in_band(n_t, n_w):
    # y(m + n_t + 1) = u(m): u(m) = w(m + n_t + 1), eq. (4) with r = (1, 0, ...), inverts it
    # exactly; the ridge may pick another nearly equivalent r, but G R = 1 within the band
    model = _model([[1.0]], [n_t])
    r = preview_inverse(model, n_w)[0]
    if n_w == 1:
        assert abs(r[0] - 1.0) < 1e-3
    f = np.linspace(0.01, 1.0, 50)  # Hz, up to the design bandwidth
    z = np.exp(2j * np.pi * f * model.dt)
    R = 1 + sum(ri * (z ** (n_t + i) - 1) for i, ri in enumerate(r, start=1))
    assert np.abs(1 - z ** -(n_t + 1) * R).max() < 0.02


@pytest.mark.parametrize("bandwidth", [1.0, None])
def test_preview_inverse_equals_a_dense_least_squares_inverse(bandwidth):
    # Independent route: the model's (circular) convolution matrix on a periodic signal whose
    # spectrum is the design spectrum at the grid frequencies; least squares over its samples.
    # None: the joint's own bandwidth, where the model falls to -3 dB (here about 7.9 Hz at 16 ms)
    g, n_t, n_w = np.array([0.1, 0.3, 0.35, 0.2, 0.05]), 1, 5
    model = _model([g], [n_t])
    band = bandwidth or model_bandwidth(model)[0]
    m = 2 * _N_FREQ  # the grid w_k = pi k / N, k = 1..N are the DFT frequencies of 2N samples
    omega = np.pi * np.arange(1, _N_FREQ + 1) / _N_FREQ
    freq = omega / (2 * np.pi * model.dt)
    amp = np.sqrt(omega**-4.0 / (1.0 + (freq / band) ** 4))
    amp[-1] /= np.sqrt(2.0)  # Nyquist: a real cosine carries twice the power of the others
    k = np.arange(m)
    w = (amp[:, None] * np.cos(omega[:, None] * k[None, :] + 0.7 * np.arange(1, _N_FREQ + 1)[:, None])).sum(axis=0)

    def conv(x):  # y(k) = sum_l g_l x(k - n_t - l), circular
        return sum(gl * np.roll(x, n_t + l) for l, gl in enumerate(g, start=1))

    b = w - conv(w)
    A = np.stack([conv(np.roll(w, -(n_t + i)) - w) for i in range(1, n_w + 1)], axis=1)
    normal = A.T @ A
    dense = np.linalg.solve(normal + _RIDGE * np.trace(normal) / n_w * np.eye(n_w), A.T @ b)
    np.testing.assert_allclose(preview_inverse(model, n_w, bandwidth=bandwidth)[0], dense, rtol=1e-5, atol=1e-7)  # the normal equations are ill-conditioned


def test_model_bandwidth_of_a_first_order_lag_and_a_dead_time():
    # g_l = (1 - a) a^(l - 1) (truncated where a^l < 1e-16): |G| = (1 - a) / |1 - a e^(-jw)| falls
    # to 1/sqrt(2) at cos w = (1 + a² - 2 (1 - a)²) / (2 a), by hand; a pure dead time never falls
    a, n_t = 0.8, 2
    g = (1 - a) * a ** np.arange(170)
    model = _model([g, [1.0]], [n_t, 3])
    edge = np.arccos((1 + a**2 - 2 * (1 - a) ** 2) / (2 * a)) / (2 * np.pi * model.dt)
    grid = 1.0 / (2 * model.dt) / _N_FREQ  # Hz between design frequencies
    band = model_bandwidth(model)
    assert edge <= band[0] < edge + grid
    assert band[1] == pytest.approx(1.0 / (2 * model.dt), rel=1e-12)
    np.testing.assert_array_equal(preview_inverse(model, 4), preview_inverse(model, 4, bandwidth=band))


def test_preview_inverse_scales_the_model_to_unit_gain():
    g = np.array([0.2, 0.5, 0.3])
    np.testing.assert_allclose(preview_inverse(_model([1.02 * g], [2]), 4), preview_inverse(_model([g], [2]), 4), atol=1e-9)


def test_model_prior_fills_a_joint_the_path_never_moves():
    model = _model([[0.2, 0.5, 0.3], [0.3, 0.4, 0.3]], [1, 2])
    w = _path()
    w[:, 1] = 0.4
    zero = Feedforward(n_w=5).fit(w, w, model=model)
    prior = Feedforward(n_w=5, prior="model").fit(w, w, model=model)
    np.testing.assert_array_equal(zero.r_[1], 0.0)
    np.testing.assert_array_equal(prior.r_[1], preview_inverse(model, 5)[1])
    np.testing.assert_array_equal(prior.r_prior_, preview_inverse(model, 5))
    np.testing.assert_array_equal(zero.r_prior_, 0.0)


def test_model_prior_on_the_learned_pipeline_of_a_linear_plant():
    plant = pl.sim.LinearPlant.second_order([30.0, 45.0], [0.6, 0.8], n_t=[1, 2], resolution=1e-5, noise_std=2e-5, seed=0)
    run = plant.execute(pl.training_motion(plant, period=0.016, seed=0))
    model = pl.identify(run.command, run.measured, dt=run.dt, period=0.016)
    train, test = _path(n=600, seed=1), _path(n=600, seed=5) * 0.5
    learned = pl.learn_path(plant, train, model, iterations=8, progress=False)
    ff = Feedforward(n_w=7, prior="model").fit(train, learned.commands, model=model)
    before = np.sqrt(np.mean((test - plant.execute(test).true) ** 2))
    after = np.sqrt(np.mean((test - plant.execute(ff.apply(test)).true) ** 2))
    assert after < before / 20


def _reversal_by_hand(ff, w):
    """The reversal part of the commands written out with numpy: sum_i r_r[j, i] tanh(v(k + o_i) / v_r)."""
    n = w.shape[0]
    out = np.zeros_like(w)
    for j in range(w.shape[1]):
        for c, o in zip(ff.r_r_[j], ff.reversal_offsets_[j]):
            t = np.arange(n) + o
            hi = np.clip(t + 1, 0, n - 1)
            lo = np.clip(t - 1, 0, n - 1)
            out[:, j] += c * np.tanh((w[hi, j] - w[lo, j]) / (2 * DT * ff.reversal_speed))
    return out


@pytest.fixture(scope="module")
def fitted_r():
    model = _model([[0.2, 0.5, 0.3], [0.3, 0.4, 0.3], [1.0]], [1, 0, 2])
    w = _path(n_joints=3)
    u = w + 1e-3 * np.tanh(np.gradient(np.roll(w, -6, axis=0), axis=0) / DT / 0.01)
    return Feedforward(n_w=4, prior="model", n_r=5, reversal_speed=0.01).fit(w, u, model=model)


def test_reversal_taps_layout(fitted_r):
    # stride 2, n_r 5: taps at 2 (n_t + 3 - i), i = 1..5, each averaged over 5 command samples
    assert fitted_r.r_r_.shape == (3, 2 * 6 + 1)
    np.testing.assert_array_equal(fitted_r.reversal_offsets_[0], np.arange(2 * (1 - 2) - 2, 2 * (1 + 2) + 3))
    np.testing.assert_array_equal(fitted_r.reversal_offsets_[2], np.arange(2 * (2 - 2) - 2, 2 * (2 + 2) + 3))
    assert fitted_r.lookahead_ == max(2 * (2 + 4), 2 * (2 + 2) + 2 + 1)


def test_apply_with_reversal_taps_is_the_formula_written_out(fitted_r):
    w = _path(n_joints=3, seed=4)
    eq4 = Feedforward.from_coefficients(fitted_r.r_, n_t=fitted_r.n_t_, stride=2, command_dt=DT).apply(w)
    np.testing.assert_allclose(fitted_r.apply(w), np.asarray(eq4) + _reversal_by_hand(fitted_r, w), atol=1e-15)


def test_level_reversal_taps_recover_a_sign_dependent_offset():
    # learned commands = path + 0.5 mrad * sign(speed): the free taps add up to it on a new path
    model = _model([[1.0]], [1])
    w = _path(n=600, n_joints=1, seed=2)
    speed = np.gradient(w[:, 0]) / DT
    u = w + 5e-4 * np.tanh(speed / 0.002)[:, None]
    ff = Feedforward(n_w=3, n_r=7, reversal_speed=0.002, reversal="level").fit(w, u, model=model)
    assert abs(ff.r_r_.sum() - 5e-4) < 5e-5
    other = _path(n=600, n_joints=1, seed=8)
    target = other + 5e-4 * np.tanh(np.gradient(other[:, 0]) / DT / 0.002)[:, None]
    moving = np.abs(np.gradient(other[:, 0])) / DT > 0.05
    err = np.abs(np.asarray(ff.apply(other)) - target)[moving]
    assert np.median(err) < 1e-4


def test_transient_reversal_taps_sum_to_zero(fitted_r):
    assert fitted_r.reversal == "transient"
    np.testing.assert_allclose(fitted_r.r_r_.sum(axis=1), 0.0, atol=1e-18)
    assert np.abs(fitted_r.r_r_).max() > 1e-6


def test_transient_taps_add_nothing_while_a_joint_keeps_its_direction(fitted_r):
    # Hand-computed: on ramps (|v| >= 0.05 rad/s = 5 v_r, tanh 1 to rounding) away from the ends,
    # every tap sees the same sign and the taps sum to zero: the commands are eq. (4)'s exactly
    n = 200
    t = np.arange(n)[:, None] * DT
    w = np.array([0.1, -0.25, 0.4]) * t + np.array([0.0, 0.3, -0.2])
    eq4 = Feedforward.from_coefficients(fitted_r.r_, n_t=fitted_r.n_t_, stride=2, command_dt=DT).apply(w)
    inner = slice(-int(fitted_r.reversal_offsets_.min()) + 2, n - fitted_r.lookahead_ - 2)
    np.testing.assert_allclose(np.asarray(fitted_r.apply(w))[inner], np.asarray(eq4)[inner], rtol=0, atol=1e-15)
    # level taps, by contrast, leave the offset sum(r_r) sign(v)
    level = Feedforward(n_w=4, prior="model", n_r=5, reversal_speed=0.01, reversal="level")
    level.fit(_path(n_joints=3), _path(n_joints=3) + 1e-3 * np.sign(np.gradient(_path(n_joints=3), axis=0)), model=_model([[1.0]] * 3, [1, 0, 2]))
    assert np.abs(level.r_r_.sum(axis=1)).max() > 1e-4


def test_transient_taps_recover_a_reversal_transient():
    # learned commands = path + a known zero-sum combination of the window-averaged speed signs
    # (a correction that starts ahead of each reversal and is gone 9 model samples after it):
    # the fit finds the coefficients, and a new path gets that correction
    from pathlearn.feedforward.filter import _dense_reversal, _reversal_offsets, _reversal_regressors

    model = _model([[1.0]], [1])
    n_r, v_r = 7, 0.002
    c = 1e-4 * np.array([2.0, 3.0, 1.0, -0.5, -1.5, -2.0, 0.0])
    c[-1] = -c[:-1].sum()
    taps = _reversal_offsets(model.n_t, 2, n_r)[0][0]

    def target(w):
        return w + (_reversal_regressors(w[:, 0], taps, 2, 1.0 / (2 * DT * v_r)) @ c)[:, None]

    w = np.concatenate([_path(n=600, n_joints=1, seed=s) for s in (2, 3)])
    ff = Feedforward(n_w=3, n_r=n_r, reversal_speed=v_r).fit(w, target(w), model=model)
    np.testing.assert_allclose(ff.r_r_[0], _dense_reversal(c, 2), atol=2e-6)
    other = _path(n=600, n_joints=1, seed=8)
    np.testing.assert_allclose(np.asarray(ff.apply(other)), target(other), atol=1e-5)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 90), cuts=st.lists(st.integers(0, 90), max_size=6), singles=st.integers(0, 12), seed=st.integers(0, 2**16))
def test_streaming_with_reversal_taps_equals_offline_for_any_split(fitted_r, n, cuts, singles, seed):
    w = np.random.default_rng(seed).standard_normal((n, 3)).cumsum(axis=0) * 1e-3
    np.testing.assert_array_equal(streamed(fitted_r, w, cuts, singles), fitted_r.apply(w))


def test_stream_state_with_past_samples(fitted_r):
    stream = fitted_r.stream()
    w = _path(n_joints=3)
    assert all(stream.step(w[k]) is None for k in range(stream.lookahead))
    np.testing.assert_array_equal(stream.step(w[stream.lookahead]), fitted_r.apply(w)[0])
    state = stream.state
    past = 1 - int(fitted_r.reversal_offsets_.min())
    assert state.buffer.shape == (stream.lookahead + 1 + past, 3) and state.emitted == 1


def test_save_load_keeps_the_prior_and_the_reversal_taps(tmp_path, fitted_r):
    loaded = Feedforward.load(fitted_r.save(tmp_path / "ff"))
    for name in ("r_", "r_r_", "r_prior_", "reversal_offsets_"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(fitted_r, name))
    assert (loaded.prior, loaded.n_r, loaded.reversal_speed, loaded.reversal_prior_std, loaded.reversal) == ("model", 5, 0.01, 1e-3, "transient")
    w = _path(n_joints=3, seed=3)
    np.testing.assert_array_equal(loaded.apply(w), fitted_r.apply(w))
    with np.load(tmp_path / "ff.npz", allow_pickle=False) as data:
        meta = json.loads(str(data["metadata"]))
    assert meta["format_version"] == 4 and meta["units"]["r_r"] == "rad" and meta["units"]["reversal_speed"] == "rad/s"


def test_round_1_version_3_files_load_as_level_taps(tmp_path, fitted_r):
    # version-3 files written before the transient taps carry no "reversal": their taps were free
    path = fitted_r.save(tmp_path / "ff")
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays.pop("metadata")))
    del meta["reversal"]
    with path.open("wb") as fh:
        np.savez(fh, metadata=np.array(json.dumps(meta)), **arrays)
    loaded = Feedforward.load(path)
    assert loaded.reversal == "level"
    w = _path(n_joints=3, seed=3)
    np.testing.assert_array_equal(loaded.apply(w), fitted_r.apply(w))


def test_loads_format_version_2_without_reversal_taps(tmp_path):
    r = np.array([[0.4, 0.3], [1.0, 0.0]])
    meta = {
        "format": "pathlearn.Feedforward",
        "format_version": 2,
        "units": {},
        "n_w": 2,
        "n_f": 0,
        "prior_std": 1.0,
        "force_prior_std": 1e-4,
        "n_t": [1, 0],
        "stride": 2,
        "command_dt": DT,
    }
    path = tmp_path / "v2.npz"
    with path.open("wb") as fh:
        np.savez(fh, metadata=np.array(json.dumps(meta)), r=r, r_f=np.zeros((2, 0)), noise_std=np.zeros(2))
    loaded = Feedforward.load(path)
    assert loaded.r_r_.shape == (2, 0) and loaded.prior == "zero"
    w = _path()
    np.testing.assert_array_equal(loaded.apply(w), Feedforward.from_coefficients(r, n_t=(1, 0), stride=2, command_dt=DT).apply(w))


def test_without_the_new_options_fit_is_eq4():
    model = _model([[0.2, 0.5, 0.3], [0.3, 0.4, 0.3]], [1, 2])
    w = _path()
    u = w + 0.1 * (np.roll(w, -6, axis=0) - w)
    a = Feedforward(n_w=5).fit(w, u, model=model)
    b = Feedforward(n_w=5, prior="zero", n_r=0, reversal_speed=1.0).fit(w, u, model=model)
    np.testing.assert_array_equal(a.r_, b.r_)
    assert a.r_r_.shape == (2, 0) and a.lookahead_ == 2 * (2 + 5)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(prior="data"), ValueError, "prior: expected one of \\('zero', 'model'\\), got 'data'"),
        (dict(n_r=-1), ValueError, "n_r"),
        (dict(n_r=3, reversal_speed=0.0), ValueError, "reversal_speed"),
        (dict(n_r=3, reversal_prior_std=-1.0), ValueError, "reversal_prior_std"),
        (dict(n_r=3, reversal="sign"), ValueError, "reversal: expected one of \\('transient', 'level'\\), got 'sign'"),
        (dict(n_r=1), ValueError, "n_r: the transient reversal taps need n_r >= 2"),
    ],
)
def test_bad_new_hyper_parameters(kwargs, error, match):
    with pytest.raises(error, match=match):
        Feedforward(n_w=3, **kwargs).fit(_path(), _path(), model=_model([[1.0], [1.0]], [1, 1]))


def test_bad_reversal_coefficients_and_model():
    with pytest.raises(pl.ShapeError, match="r_r: expected stride \\(n_r \\+ 1\\) \\+ 1 columns"):
        Feedforward.from_coefficients(np.ones((1, 2)), n_t=(1,), stride=2, command_dt=DT, r_r=np.ones((1, 4)))
    with pytest.raises(TypeError, match="model: expected JointModels"):
        preview_inverse("model", 3)


@pytest.fixture(scope="module")
def plant_run():
    plant = pl.sim.LinearPlant.second_order([30.0, 45.0], [0.6, 0.8], n_t=[1, 2], resolution=1e-5, noise_std=2e-5, seed=0)
    return plant.execute(pl.training_motion(plant, period=0.016, seed=0))


def test_prior_runs_give_a_joint_the_paths_never_move_the_runs_filter(plant_run):
    model = _model([[0.2, 0.5, 0.3], [0.3, 0.4, 0.3]], [1, 2])
    w = _path()
    w[:, 1] = 0.4  # joint 2 never moves on the path
    u = w + 0.1 * (np.roll(w, -6, axis=0) - w)
    params = dict(n_w=5, prior="model", n_r=5)
    ff = Feedforward(**params).fit(w, u, model=model, prior_runs=plant_run)
    runs_only = Feedforward(**params).fit(plant_run.measured, plant_run.command, model=model)
    # joint 2: the runs' fit is the prior mean, and without data the paths' fit keeps it exactly
    np.testing.assert_array_equal(ff.r_prior_[1], runs_only.r_[1])
    np.testing.assert_array_equal(ff.r_[1], runs_only.r_[1])
    np.testing.assert_array_equal(ff.r_r_[1], runs_only.r_r_[1])
    # joint 1, which the path moves, is fitted as without the runs
    without = Feedforward(**params).fit(w, u, model=model)
    np.testing.assert_array_equal(ff.r_prior_[0], preview_inverse(model, 5)[0])
    np.testing.assert_array_equal(ff.r_[0], without.r_[0])
    np.testing.assert_array_equal(ff.r_r_[0], without.r_r_[0])
    # a list of runs is the same as one run
    np.testing.assert_array_equal(Feedforward(**params).fit(w, u, model=model, prior_runs=[plant_run]).r_, ff.r_)


def test_bad_prior_runs(plant_run):
    model = _model([[1.0], [1.0]], [1, 1])
    w = _path()
    with pytest.raises(ValueError, match="prior_runs: not with force taps \\(n_f = 2\\)"):
        Feedforward(n_w=3, n_f=2).fit(w, w, model=model, forces=np.ones_like(w), prior_runs=plant_run)
    with pytest.raises(TypeError, match="prior_runs\\[1\\]: expected a Run \\(measured, command, dt\\), got ndarray"):
        Feedforward(n_w=3).fit(w, w, model=model, prior_runs=[plant_run, w])
    with pytest.raises(pl.PeriodError, match="prior_runs: the run's dt 0.004 s differs from model.command_dt 0.008 s"):
        Feedforward(n_w=3).fit(
            w, w, model=model, prior_runs=SimpleNamespace(measured=np.asarray(plant_run.measured), command=np.asarray(plant_run.command), dt=0.004)
        )
    with pytest.raises(ValueError, match="prior_runs: expected a Run or a non-empty list"):
        Feedforward(n_w=3).fit(w, w, model=model, prior_runs=[])


def _band_gram_by_hand(g, n_t, n_w, dt, band):
    """Q = sum_k W_k Re(conj(a_k) a_k^T) / sum_k W_k over the design grid, a_k = G(w_k) (z_k^(n_t + i) - 1),
    W = 1 / (1 + (f / band)^4), written as a plain loop."""
    q, total = np.zeros((n_w, n_w)), 0.0
    g = np.asarray(g) / np.sum(g)
    for k in range(1, _N_FREQ + 1):
        w = np.pi * k / _N_FREQ
        weight = 1.0 / (1.0 + (w / (2 * np.pi * dt) / band) ** 4)
        G = sum(gl * np.exp(-1j * w * (n_t + l)) for l, gl in enumerate(g, start=1))
        a = G * (np.exp(1j * w * (n_t + np.arange(1, n_w + 1))) - 1.0)
        q += weight * np.real(np.outer(a.conj(), a))
        total += weight
    return q / total


def test_model_prior_equals_a_dense_regularised_fit():
    # Independent route: r = r0 + argmin |t - Phi d|² / sigma² + d' (I / prior_std² + Q / s²) d, with
    # Q by hand, s = factor x the model's relative error on the path (by hand: the model's FIR
    # prediction of w from u, its mean removed, over std(w)) and sigma² the least-squares
    # residual variance, as the Kalman filter takes it (its random walks move r by far less)
    g, n_t, n_w = [0.2, 0.5, 0.3], 1, 4
    model = _model([g], [n_t], stride=1)
    w = _path(n=400, n_joints=1, seed=2)
    u = w + 0.2 * (np.roll(w, -3, axis=0) - w) + 0.05 * (np.roll(w, -4, axis=0) - w)  # a plant that is not the model
    ff = Feedforward(n_w=n_w, prior="model").fit(pl.TimeSeries(w, DT), pl.TimeSeries(u, DT), model=model)
    pred = np.array([sum(gl * u[max(k - n_t - l, 0), 0] for l, gl in enumerate(g, start=1)) for k in range(w.shape[0])])
    err = w[:, 0] - pred
    rho = np.sqrt(np.mean((err - err.mean()) ** 2)) / np.std(w[:, 0])
    band = model_bandwidth(model)[0]
    precision = np.eye(n_w) + _band_gram_by_hand(g, n_t, n_w, DT, band) / (_MODEL_ERROR_FACTOR * rho) ** 2
    r0 = preview_inverse(model, n_w)[0]
    offsets = n_t + np.arange(1, n_w + 1)
    idx = np.minimum(np.arange(w.shape[0])[:, None] + offsets, w.shape[0] - 1)
    phi = w[idx, 0] - w[:, :1]
    t = u[:, 0] - w[:, 0] - phi @ r0
    ls = np.linalg.lstsq(phi, t, rcond=None)[0]
    sigma2 = np.sum((t - phi @ ls) ** 2) / (t.size - n_w)
    dense = r0 + np.linalg.solve(phi.T @ phi / sigma2 + precision, phi.T @ t / sigma2)
    assert 1e-3 < rho < 0.1
    np.testing.assert_allclose(ff.r_[0], dense, rtol=2e-3, atol=1e-4)
    np.testing.assert_array_equal(ff.r_prior_[0], r0)


def test_a_path_the_model_explains_leaves_the_model_prior_in_place():
    # commands whose model response is the path (the model is exact for them): the model's error on
    # the path is 0, so nothing the path says may move the model's inverse over the band; with the
    # zero prior the same data pull the coefficients far from it
    g, n_t = np.array([0.2, 0.5, 0.3]), 1
    model = _model([g], [n_t], stride=1)
    u = _path(n=400, n_joints=1, seed=3)
    w = model.predict(u)  # w(k) = sum_l g_l u(k - n_t - l), u held before the start
    ff = Feedforward(n_w=5, prior="model").fit(pl.TimeSeries(w, DT), pl.TimeSeries(u, DT), model=model)
    zero = Feedforward(n_w=5).fit(pl.TimeSeries(w, DT), pl.TimeSeries(u, DT), model=model)
    np.testing.assert_allclose(ff.r_[0], ff.r_prior_[0], atol=1e-6)
    assert np.abs(zero.r_[0] - ff.r_prior_[0]).max() > 0.05


def _sines(freq, seconds=6.0, rest=0.5, amplitude=0.2, phase=0.3):
    """A sine of ``freq`` Hz under a sin² envelope, at rest before and after (1, joint)."""
    t = np.arange(int(round((seconds + 2 * rest) / DT)) + 1) * DT
    envelope = np.sin(np.pi * np.clip((t - rest) / seconds, 0.0, 1.0)) ** 2
    return pl.TimeSeries((amplitude * envelope * np.sin(2 * np.pi * freq * (t - rest) + phase))[:, None], DT)


def test_model_prior_corrects_a_lightly_damped_joint_at_seven_times_its_training_frequency():
    # the benchmark's 'light damping' plant, one joint: 12 rad/s, damping 0.2 (resonance 1.9 Hz),
    # 32 ms of dead time; identified from the 200-sample excitation at 16 ms, trained on 0.3 Hz.
    # Seeds 0-4: eq. (4) 14-30x at 2 Hz, ours 105-291x (112x on this one)
    plant = pl.sim.LinearPlant.second_order([12.0], [0.2], n_t=3, noise_std=2e-5, resolution=1e-5, seed=0)
    run = plant.execute(pl.training_motion(plant, period=0.016, seed=0))
    model = pl.identify(run.command, run.measured, dt=run.dt, period=0.016)
    train = _sines(0.3)
    learned = pl.learn_path(plant, train, model, iterations=8, progress=False)
    test = _sines(2.0)

    def factor(ff):
        return _rms_error(plant, test, test) / _rms_error(plant, test, ff.apply(test))

    assert factor(Feedforward(n_w=7).fit(train, learned.commands, model=model)) < 40
    assert factor(Feedforward(n_w=7, prior="model").fit(train, learned.commands, model=model)) > 80


def _rms_error(plant, w, u):
    return float(np.sqrt(np.mean((np.asarray(w) - plant.execute(u).true) ** 2)))
