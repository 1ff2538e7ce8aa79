import json

import numpy as np
import pytest
from chunked_stream import streamed
from hypothesis import given, settings
from hypothesis import strategies as st

import pathlearn as pl
from pathlearn.feedforward import Feedforward
from pathlearn.identification import JointModels
from pathlearn.sim import LinearPlant

DT = 0.008


def _model(n_t, stride=1):
    n = len(n_t)
    return JointModels(dt=stride * DT, command_dt=DT, n_t=tuple(n_t), g=tuple(np.ones(1) for _ in n_t), g0=np.zeros(n), noise_std=np.zeros(n))


def _rich_path(n=400, n_joints=1, rest=20, seed=0):
    """Sum of sines (rich enough to identify every coefficient), at rest before and after."""
    rng = np.random.default_rng(seed)
    t = np.arange(n - 2 * rest) * DT
    w = np.zeros((n, n_joints))
    for j in range(n_joints):
        f = rng.uniform(0.3, 6.0, 4)
        moving = sum(0.05 * np.sin(2 * np.pi * fi * t + rng.uniform(0, 6)) for fi in f) * np.sin(np.pi * t / t[-1]) ** 2
        w[rest : n - rest, j] = moving
    return w


def _all_pole_inverse_plant(r, n_t):
    """A plant whose exact inverse is eq. (4) with coefficients ``r`` and dead time ``n_t``:
    u(k) = (1 - sum r) w(k) + sum_i r_i w(k + n_t + i), solved for the output."""
    n_w = r.size
    a = np.zeros(n_t + n_w + 1)
    a[0] = r[-1]
    for i in range(1, n_w):
        a[n_w - i] = r[i - 1]
    a[-1] = 1.0 - r.sum()
    return LinearPlant([[1.0]], [a], n_t=n_t + n_w - 1)


def _inverse_commands(plant, w):
    """The commands that make ``plant`` (B = [1], A) follow ``w`` exactly: u = A(q) w shifted."""
    a, d = plant._a[0], plant.n_t[0] + 1
    padded = np.concatenate([w[:, 0], np.full(d, w[-1, 0])])
    return np.array([sum(a[i] * padded[k + d - i] for i in range(a.size) if k + d - i >= 0) for k in range(w.shape[0])])[:, None]


def test_recovers_an_exact_finite_inverse():
    r_true, n_t = np.array([0.3, -0.1, 1.1]), 2
    plant = _all_pole_inverse_plant(r_true, n_t)
    w = _rich_path()
    u_new = _inverse_commands(plant, w)
    np.testing.assert_allclose(plant.execute(u_new).true, w, atol=1e-12)  # u_new is the plant's exact inverse
    w0, u0 = w.copy(), u_new.copy()
    ff = Feedforward(n_w=3).fit(w, u_new, model=_model([n_t]))
    np.testing.assert_array_equal(w, w0)
    np.testing.assert_array_equal(u_new, u0)
    np.testing.assert_allclose(ff.r_[0], r_true, atol=1e-7)
    np.testing.assert_allclose(ff.apply(w), u_new, atol=1e-9)
    # and on a path it was not trained on
    other = _rich_path(seed=9)
    np.testing.assert_allclose(plant.execute(ff.apply(other)).true, other, atol=1e-7)


def test_pure_dead_time_gives_one_unit_coefficient():
    w = _rich_path(n_joints=2)
    n_t = (3, 1)
    u_new = np.column_stack([np.concatenate([w[n + 1 :, j], np.full(n + 1, w[-1, j])]) for j, n in enumerate(n_t)])
    ff = Feedforward(n_w=4).fit(w, u_new, model=_model(n_t))
    np.testing.assert_allclose(ff.r_, [[1, 0, 0, 0], [1, 0, 0, 0]], atol=1e-8)


def test_stride_spaces_the_lookahead():
    w = _rich_path(n_joints=1)
    ff = Feedforward(n_w=2).fit(w, w + 0.1 * (np.roll(w, -6, axis=0) - w), model=_model([2], stride=2))
    np.testing.assert_array_equal(ff.offsets_, [[6, 8]])
    assert ff.lookahead_ == 8 and ff.stride_ == 2


def test_joint_that_never_moves_gets_zero_coefficients():
    w = _rich_path(n_joints=2)
    w[:, 1] = 0.7
    ff = Feedforward(n_w=3).fit(w, w, model=_model([1, 1]))
    np.testing.assert_array_equal(ff.r_[1], 0.0)
    np.testing.assert_array_equal(ff.apply(w)[:, 1], 0.7)


def test_several_paths():
    r_true, n_t = np.array([0.3, -0.1, 1.1]), 2
    plant = _all_pole_inverse_plant(r_true, n_t)
    paths = [_rich_path(n=200, seed=s) for s in (1, 2)]
    ff = Feedforward(n_w=3).fit(paths, [_inverse_commands(plant, w) for w in paths], model=_model([n_t]))
    np.testing.assert_allclose(ff.r_[0], r_true, atol=1e-7)


@pytest.fixture(scope="module")
def fitted():
    r = [[0.4, 0.3, -0.2, 0.1, 0.05], [1.0, 0.0, 0.0, 0.0, 0.0], [0.2, 0.2, 0.2, 0.2, 0.2]]
    return Feedforward.from_coefficients(r, n_t=(2, 0, 4), stride=2, command_dt=DT)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 80), cuts=st.lists(st.integers(0, 80), max_size=6), singles=st.integers(0, 10), seed=st.integers(0, 2**16))
def test_streaming_equals_offline_for_any_split(fitted, n, cuts, singles, seed):
    w = np.random.default_rng(seed).standard_normal((n, 3))
    np.testing.assert_array_equal(streamed(fitted, w, cuts, singles), fitted.apply(w))


def test_stream_state_and_reset(fitted):
    w = np.random.default_rng(0).standard_normal((40, 3))
    stream = fitted.stream()
    assert stream.lookahead == fitted.lookahead_ == 2 * (4 + 5)
    assert all(stream.step(w[k]) is None for k in range(stream.lookahead))
    first = stream.step(w[stream.lookahead])
    np.testing.assert_array_equal(first, fitted.apply(w)[0])
    state = stream.state
    assert state.count == stream.lookahead + 1 and state.emitted == 1 and not state.buffer.flags.writeable
    stream.reset()
    assert stream.state.count == 0 and stream.process(np.zeros((0, 3))).shape == (0, 3)


def test_save_load_round_trip_is_exact(tmp_path, fitted):
    path = fitted.save(tmp_path / "ff")
    loaded = Feedforward.load(path)
    np.testing.assert_array_equal(loaded.r_, fitted.r_)
    assert (loaded.n_t_, loaded.stride_, loaded.command_dt_, loaded.n_w) == (fitted.n_t_, fitted.stride_, fitted.command_dt_, 5)
    w = np.random.default_rng(1).standard_normal((50, 3))
    np.testing.assert_array_equal(loaded.apply(w), fitted.apply(w))
    with np.load(path, allow_pickle=False) as data:
        assert json.loads(str(data["metadata"]))["units"]["command_dt"] == "s"


def test_estimator_contract():
    ff = Feedforward(n_w=4, prior_std=2.0)
    assert vars(ff) == {
        "n_w": 4,
        "n_f": 0,
        "prior_std": 2.0,
        "force_prior_std": 1e-4,
        "prior": "zero",
        "n_r": 0,
        "reversal_speed": 0.002,
        "reversal_prior_std": 1e-3,
        "reversal": "transient",
        "static": "auto",
        "static_prior_std": 7e-5,
        "direction": "speed",
    }  # __init__ stores hyper-parameters only
    for call in (lambda: ff.apply(np.zeros((5, 1))), ff.stream, lambda: ff.save("x")):
        with pytest.raises(pl.NotFittedError, match="not fitted yet"):
            call()
    w = _rich_path()
    assert ff.fit(w, w, model=_model([1])) is ff
    assert not ff.r_.flags.writeable and ff.noise_std_.shape == (1,)
    assert ff.r_f_.shape == (1, 0) and not ff.r_f_.flags.writeable


def test_learned_pipeline_corrects_an_untrained_path():
    plant = LinearPlant.second_order([40.0], [0.7], n_t=2, resolution=1e-5, noise_std=2e-5, seed=0)
    run = plant.execute(pl.training_motion(plant, seed=0))
    with pytest.warns(UserWarning, match="top of the search"):  # at 8 ms the slow joint needs more than 20 taps
        model = pl.identify(run.command, run.measured, dt=run.dt, period=run.dt, max_n_g=20)
    train, test = _rich_path(n=500, seed=3) + 0.2, _rich_path(n=500, seed=4) - 0.1
    learned = pl.learn_path(plant, train, model, iterations=8, progress=False)
    ff = Feedforward(n_w=7).fit(train, learned.commands, model=model)
    before = np.sqrt(np.mean((test - plant.execute(test).true) ** 2))
    after = np.sqrt(np.mean((test - plant.execute(ff.apply(test)).true) ** 2))
    assert after < before / 20


@pytest.mark.parametrize(
    "w, u_new, error, match",
    [
        (np.zeros((50, 2)), np.zeros((50, 2)), pl.ShapeError, "w\\[0\\]: expected 1 joints"),
        (np.zeros((50, 1)), np.zeros((49, 1)), pl.ShapeError, "u_new\\[0\\]: expected shape \\(50, 1\\) like w\\[0\\]"),
        ([np.zeros((50, 1))], [np.zeros((50, 1))] * 2, pl.ShapeError, "u_new: expected 1 paths like w"),
        (np.full((50, 1), np.inf), np.zeros((50, 1)), pl.NonFiniteError, "w\\[0\\]: sample 0, joint 0"),
        (np.zeros((1, 1)), np.zeros((1, 1)), pl.ShapeError, "w\\[0\\]: expected at least 2 samples"),
    ],
)
def test_bad_fit_input(w, u_new, error, match):
    with pytest.raises(error, match=match):
        Feedforward(n_w=3).fit(w, u_new, model=_model([1]))


def test_bad_hyper_parameters_and_model():
    w = _rich_path()
    with pytest.raises(ValueError, match="n_w: expected an integer >= 1"):
        Feedforward(n_w=0).fit(w, w, model=_model([1]))
    with pytest.raises(ValueError, match="prior_std"):
        Feedforward(prior_std=-1.0).fit(w, w, model=_model([1]))
    with pytest.raises(TypeError, match="model: expected JointModels"):
        Feedforward().fit(w, w, model=None)


@pytest.mark.parametrize(
    "r, kwargs, error, match",
    [
        (np.ones(3), {}, pl.ShapeError, "r: expected an array of shape \\(n_joints, n_w\\)"),
        (np.ones((2, 3)), {"n_t": (1,)}, pl.ShapeError, "n_t: expected 2 dead times"),
        (np.ones((1, 3)), {"stride": 0}, ValueError, "stride: expected an integer >= 1"),
        (np.full((1, 3), np.nan), {}, pl.NonFiniteError, "r: joint 0, tap 0 is nan"),
        (np.where(np.arange(18).reshape(3, 6) == 16, np.nan, 0.1), {"n_t": (1, 1, 1)}, pl.NonFiniteError, "r: joint 2, tap 4 is nan"),
        (np.ones((1, 3)), {"command_dt": 0.0}, ValueError, "command_dt"),
    ],
)
def test_bad_coefficients(r, kwargs, error, match):
    args = {"n_t": (1,) * np.atleast_2d(r).shape[0], "command_dt": DT, **kwargs}
    with pytest.raises(error, match=match):
        Feedforward.from_coefficients(r, **args)


def test_bad_stream_input(fitted):
    stream = fitted.stream()
    with pytest.raises(pl.ShapeError, match="w_k: expected 3 values"):
        stream.step(np.zeros(2))
    with pytest.raises(pl.ShapeError, match="chunk: expected 3 joints"):
        stream.process(np.zeros((4, 2)))
    with pytest.raises(pl.ShapeError, match="w: expected 3 joints"):
        fitted.apply(np.zeros((4, 2)))


# ---------------------------------------------------------------------------------------------
# Eq. (5): the force taps
# ---------------------------------------------------------------------------------------------


def _rich_forces(n=400, n_joints=1, rest=20, seed=10):
    """Smooth joint-space forces (N m): a few N m offset plus a sum of sines, constant at rest."""
    rng = np.random.default_rng(seed)
    f = np.empty((n, n_joints))
    t = np.clip(np.arange(n) - rest, 0, n - 2 * rest) * DT
    for j in range(n_joints):
        freq = rng.uniform(0.3, 5.0, 3)
        f[:, j] = rng.uniform(-5, 5) + sum(2.0 * np.sin(2 * np.pi * fi * t + rng.uniform(0, 6)) for fi in freq)
    return f


@pytest.fixture(scope="module")
def fitted5():
    r = [[0.4, 0.3, -0.2, 0.1, 0.05], [1.0, 0.0, 0.0, 0.0, 0.0], [0.2, 0.2, 0.2, 0.2, 0.2]]
    r_f = [[3e-5, -1e-5, 2e-5], [0.0, 0.0, 0.0], [-4e-5, 5e-5, 1e-5]]
    return Feedforward.from_coefficients(r, r_f, n_t=(2, 0, 4), stride=2, command_dt=DT)


def _by_hand(ff, w, f, c):
    """Eq. (5) written out with Python loops: an independent implementation of the formula."""
    n, m = w.shape
    out = np.empty_like(w)
    for k in range(n):
        for j in range(m):
            acc = w[k, j]
            for i in range(ff.r_.shape[1]):
                acc += ff.r_[j, i] * (w[min(k + ff.stride_ * (ff.n_t_[j] + i + 1), n - 1), j] - w[k, j])
            for i in range(ff.r_f_.shape[1]):
                acc += ff.r_f_[j, i] * (f[min(k + ff.stride_ * (ff.n_t_[j] + i + 1), n - 1), j] - c[k, j])
            out[k, j] = acc
    return out


def test_apply_is_eq5_written_out(fitted5, rng):
    w, f, c = rng.standard_normal((30, 3)), rng.standard_normal((30, 3)), rng.standard_normal((30, 3))
    np.testing.assert_allclose(fitted5.apply(w, f), _by_hand(fitted5, w, f, f), rtol=0, atol=1e-14)
    np.testing.assert_allclose(fitted5.apply(w, f, current=c), _by_hand(fitted5, w, f, c), rtol=0, atol=1e-14)
    assert fitted5.offsets_.shape == (3, 5) and fitted5.lookahead_ == 2 * (4 + 5)


def test_current_force_enters_as_a_static_gain(fitted5, rng):
    # u(k) with a current force c equals the prediction's u plus (sum_i r_fi) (f(k) - c(k))
    w, f, c = rng.standard_normal((40, 3)), rng.standard_normal((40, 3)), rng.standard_normal((40, 3))
    expected = fitted5.apply(w, f) + fitted5.r_f_.sum(axis=1) * (f - c)
    np.testing.assert_allclose(fitted5.apply(w, f, current=c), expected, rtol=0, atol=1e-15)


def test_zero_forces_give_exactly_eq4():
    w = _rich_path(n_joints=2)
    u_new = w + 0.3 * (np.roll(w, -4, axis=0) - w)
    model = _model([2, 1], stride=2)
    eq4 = Feedforward(n_w=5).fit(w, u_new, model=model)
    eq5 = Feedforward(n_w=5, n_f=3).fit(w, u_new, model=model, forces=np.zeros_like(w))
    np.testing.assert_array_equal(eq5.r_, eq4.r_)
    np.testing.assert_array_equal(eq5.noise_std_, eq4.noise_std_)
    np.testing.assert_array_equal(eq5.r_f_, np.zeros((2, 3)))
    other = _rich_path(n_joints=2, seed=5)
    np.testing.assert_array_equal(eq5.apply(other, np.zeros_like(other)), eq4.apply(other))
    # a hand-made eq. (5) with zero forces is eq. (4) to the bit, whatever its force taps
    r = np.array([[0.2, 0.5, 0.1], [0.9, 0.0, 0.3]])
    plain = Feedforward.from_coefficients(r, n_t=(1, 0), command_dt=DT)
    forced = Feedforward.from_coefficients(r, [[1e-3, -2e-3, 5e-4, 1e-4], [3e-4, 0.0, -1e-3, 2e-3]], n_t=(1, 0), command_dt=DT)
    np.testing.assert_array_equal(forced.apply(other, np.zeros_like(other)), plain.apply(other))


def test_constant_forces_carry_no_information():
    # eq. (5) only sees changes of force: a constant preload gives the coefficients of eq. (4)
    w = _rich_path(n_joints=2)
    u_new = w + 0.3 * (np.roll(w, -4, axis=0) - w)
    model = _model([2, 1])
    eq4 = Feedforward(n_w=5).fit(w, u_new, model=model)
    eq5 = Feedforward(n_w=5, n_f=4).fit(w, u_new, model=model, forces=np.full_like(w, 6.7))
    np.testing.assert_array_equal(eq5.r_, eq4.r_)
    np.testing.assert_array_equal(eq5.r_f_, 0.0)


@pytest.mark.parametrize("n_w, n_f", [(3, 5), (7, 7), (4, 2)])
def test_recovers_a_known_force_dependent_filter(n_w, n_f):
    # A synthetic plant whose exact inverse is eq. (5): the commands that make it follow w under
    # the contact forces f are u_new = eq. (5) with known r_w and r_f (rad per N m).
    rng = np.random.default_rng(n_w * 10 + n_f)
    r_w = rng.uniform(-0.3, 0.6, (2, n_w))
    r_f = rng.uniform(-8e-5, 8e-5, (2, n_f))
    plant_inverse = Feedforward.from_coefficients(r_w, r_f, n_t=(2, 1), stride=2, command_dt=DT)
    w, f = _rich_path(n=600, n_joints=2, seed=1), _rich_forces(n=600, n_joints=2, seed=2)
    u_new = plant_inverse.apply(w, f)
    w0, f0 = w.copy(), f.copy()
    ff = Feedforward(n_w=n_w, n_f=n_f).fit(w, u_new, model=_model([2, 1], stride=2), forces=f)
    np.testing.assert_array_equal(w, w0)
    np.testing.assert_array_equal(f, f0)
    np.testing.assert_allclose(ff.r_, r_w, rtol=0, atol=1e-7)
    np.testing.assert_allclose(ff.r_f_, r_f, rtol=0, atol=1e-10)
    # an untrained path under untrained forces
    w2, f2 = _rich_path(n=500, n_joints=2, seed=7), _rich_forces(n=500, n_joints=2, seed=8)
    np.testing.assert_allclose(ff.apply(w2, f2), plant_inverse.apply(w2, f2), rtol=0, atol=1e-9)
    # eq. (4) on the same data cannot explain the force part
    eq4 = Feedforward(n_w=n_w).fit(w, u_new, model=_model([2, 1], stride=2))
    assert np.abs(eq4.apply(w2) - plant_inverse.apply(w2, f2)).max() > 100 * np.abs(ff.apply(w2, f2) - plant_inverse.apply(w2, f2)).max()


def test_recovers_force_taps_from_noisy_learned_commands():
    r_w, r_f = np.array([[0.5, 0.3, 0.2]]), np.array([[6e-5, -3e-5, 2e-5]])
    truth = Feedforward.from_coefficients(r_w, r_f, n_t=(1,), command_dt=DT)
    paths = [(_rich_path(n=800, seed=s), _rich_forces(n=800, seed=s + 50)) for s in (3, 4)]
    noise = np.random.default_rng(0)
    u = [truth.apply(w, f) + 1e-6 * noise.standard_normal(w.shape) for w, f in paths]  # 1 urad of noise
    ff = Feedforward(n_w=3, n_f=3).fit([w for w, _ in paths], u, model=_model([1]), forces=[f for _, f in paths])
    np.testing.assert_allclose(ff.r_f_, r_f, rtol=0, atol=3e-6)
    assert ff.noise_std_[0] == pytest.approx(1e-6, rel=0.1)


def test_force_regressors_that_vanish_to_rounding_leave_their_taps_at_zero():
    # e.g. the contact torque on an axis through the contact point: 1e-16 N m of rounding
    w = _rich_path(n_joints=2)
    f = _rich_forces(n_joints=2)
    f[:, 1] = 1e-16 * np.random.default_rng(0).standard_normal(f.shape[0])
    u_new = Feedforward.from_coefficients([[0.3, 0.2], [0.4, 0.1]], [[5e-5, 1e-5], [0.0, 0.0]], n_t=(1, 1), command_dt=DT).apply(w, f)
    ff = Feedforward(n_w=2, n_f=2).fit(w, u_new, model=_model([1, 1]), forces=f)
    np.testing.assert_array_equal(ff.r_f_[1], 0.0)
    np.testing.assert_allclose(ff.r_[1], [0.4, 0.1], atol=1e-8)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 80),
    cuts=st.lists(st.integers(0, 80), max_size=6),
    singles=st.integers(0, 10),
    seed=st.integers(0, 2**16),
    sensed=st.booleans(),
)
def test_streaming_with_forces_equals_offline_for_any_split(fitted5, n, cuts, singles, seed, sensed):
    rng = np.random.default_rng(seed)
    w, f, c = rng.standard_normal((n, 3)), rng.standard_normal((n, 3)), rng.standard_normal((n, 3))
    stream = fitted5.stream()
    out = []
    bounds = sorted({min(x, n) for x in cuts} | {0, n})

    def cur(m):  # the current forces of the next m commands (sensed ones, or None: predicted)
        first = stream.state.emitted
        return c[first : first + m] if sensed else None

    for lo, hi in zip(bounds[:-1], bounds[1:]):
        head = min(singles, hi - lo)
        for k in range(lo, lo + head):
            now = cur(stream.completes(1))
            row = stream.step(w[k], f[k], current=None if now is None or not len(now) else now[0])
            if row is not None:
                out.append(row[None])
        out.append(stream.process(w[lo + head : hi], f[lo + head : hi], current=cur(stream.completes(hi - lo - head))))
    out.append(stream.flush(current=cur(n - stream.state.emitted)))
    expected = fitted5.apply(w, f, current=c if sensed else None)
    np.testing.assert_array_equal(np.concatenate(out), expected)
    assert stream.state.count == 0


def test_stream_state_with_forces(fitted5, rng):
    w, f = rng.standard_normal((40, 3)), rng.standard_normal((40, 3))
    stream = fitted5.stream()
    assert stream.n_f == 3 and stream.completes(stream.lookahead) == 0 and stream.completes(stream.lookahead + 3) == 3
    stream.process(w[:10], f[:10])
    state = stream.state
    assert state.count == 10 and not state.forces.flags.writeable
    np.testing.assert_array_equal(state.forces[9], f[9])


def test_eq4_stream_holds_no_forces(fitted):
    assert fitted.stream().state.forces is None and fitted.stream().n_f == 0


def test_save_load_keeps_the_force_taps(tmp_path, fitted5, rng):
    path = fitted5.save(tmp_path / "ff5.npz")
    loaded = Feedforward.load(path)
    np.testing.assert_array_equal(loaded.r_f_, fitted5.r_f_)
    np.testing.assert_array_equal(loaded.r_, fitted5.r_)
    assert (loaded.n_f, loaded.force_prior_std, loaded.n_t_, loaded.stride_) == (3, fitted5.force_prior_std, (2, 0, 4), 2)
    w, f = rng.standard_normal((50, 3)), rng.standard_normal((50, 3))
    np.testing.assert_array_equal(loaded.apply(w, f), fitted5.apply(w, f))
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["metadata"]))
    assert meta["format_version"] == 4 and meta["n_f"] == 3 and meta["units"]["r_f"] == "rad/(N m)"


def test_loads_format_version_1_as_eq4(tmp_path, fitted):
    # the layout written before the force taps existed
    meta = {
        "format": "pathlearn.Feedforward",
        "format_version": 1,
        "units": {},
        "n_w": 5,
        "prior_std": 1.0,
        "n_t": list(fitted.n_t_),
        "stride": fitted.stride_,
        "command_dt": fitted.command_dt_,
    }
    path = tmp_path / "v1.npz"
    with path.open("wb") as fh:
        np.savez(fh, metadata=np.array(json.dumps(meta)), r=fitted.r_, noise_std=fitted.noise_std_)
    loaded = Feedforward.load(path)
    assert loaded.r_f_.shape == (3, 0)
    w = np.random.default_rng(2).standard_normal((30, 3))
    np.testing.assert_array_equal(loaded.apply(w), fitted.apply(w))
    meta["format_version"] = 7
    with path.open("wb") as fh:
        np.savez(fh, metadata=np.array(json.dumps(meta)), r=fitted.r_, noise_std=fitted.noise_std_)
    with pytest.raises(pl.FormatError, match="expected a pathlearn.Feedforward file of format version 1 or 2 or 3"):
        Feedforward.load(path)


def test_learned_contact_pipeline_on_the_simulated_robot(r3_kinematics):
    # learn_path in contact, eq. (5) trained with the predicted forces, applied to another speed
    robot = pl.sim.ManutecR3()
    contact = pl.contact.ContourContact(pl.contact.Contour.irregular(r3_kinematics.position(robot.home)))
    contact_robot = pl.sim.ManutecR3(contact=contact)
    ident = robot.execute(pl.training_motion(robot, period=0.016))
    model = pl.identify(ident.command, ident.measured, dt=ident.dt, period=0.016)

    def q(speed):
        return pl.paths.to_joints(pl.contact.tracking_path(contact, speed), r3_kinematics, q0=robot.home, limits=robot.limits)

    train, test = q(0.25), q(0.125)
    learned = pl.learn_path(contact_robot, train, model, iterations=5, progress=False)
    forces = [pl.contact.predicted_joint_forces(x, r3_kinematics, contact.nominal()) for x in (train, test)]
    ff = Feedforward(n_w=7, n_f=7).fit(train, learned.commands, model=model, forces=forces[0])
    assert np.abs(ff.r_f_).max() < 1e-3  # rad per N m: the servo yields little to the contact
    u, _ = pl.learning.within_limits(test, ff.apply(test, forces[1]), robot.limits, robot.dt)
    before = np.mean(np.abs(test - contact_robot.execute(test).measured))
    after = np.mean(np.abs(test - contact_robot.execute(u).measured))
    assert after < before / 5


@pytest.mark.parametrize(
    "n_f, kwargs, error, match",
    [
        (3, {}, ValueError, "forces: expected the predicted joint forces \\(N, n_joints\\) N m of each path for the n_f = 3 force taps, got None"),
        (0, {"forces": np.zeros((50, 1))}, ValueError, "forces: this Feedforward has no force taps \\(n_f = 0\\)"),
        (0, {"current": np.zeros((50, 1))}, ValueError, "current: this Feedforward has no force taps \\(n_f = 0\\)"),
        (3, {"forces": np.zeros((49, 1))}, pl.ShapeError, "forces\\[0\\]: expected shape \\(50, 1\\) like w\\[0\\], got \\(49, 1\\)"),
        (3, {"forces": np.zeros((50, 2))}, pl.ShapeError, "forces\\[0\\]: expected 1 joints"),
        (3, {"forces": [np.zeros((50, 1))] * 2}, pl.ShapeError, "forces: expected 1 paths like w, got 2"),
        (3, {"forces": np.zeros((50, 1)), "current": np.zeros((48, 1))}, pl.ShapeError, "current\\[0\\]: expected shape \\(50, 1\\)"),
        (3, {"forces": np.full((50, 1), np.nan)}, pl.NonFiniteError, "forces\\[0\\]: sample 0, joint 0 is nan"),
    ],
)
def test_bad_force_input_to_fit(n_f, kwargs, error, match):
    w = np.zeros((50, 1))
    with pytest.raises(error, match=match):
        Feedforward(n_w=3, n_f=n_f).fit(w, w, model=_model([1]), **kwargs)


def test_bad_force_hyper_parameters():
    w = _rich_path()
    with pytest.raises(ValueError, match="n_f: expected an integer >= 0"):
        Feedforward(n_f=-1).fit(w, w, model=_model([1]))
    with pytest.raises(ValueError, match="force_prior_std"):
        Feedforward(n_f=2, force_prior_std=0.0).fit(w, w, model=_model([1]), forces=w)
    with pytest.raises(pl.ShapeError, match="r_f: expected an array of shape \\(2, n_f\\)"):
        Feedforward.from_coefficients(np.ones((2, 3)), np.ones(3), n_t=(1, 1), command_dt=DT)


def test_bad_force_input_to_apply_and_stream(fitted, fitted5):
    w = np.zeros((30, 3))
    with pytest.raises(ValueError, match="forces: expected the predicted joint forces \\(N, n_joints\\) N m along w for the n_f = 3"):
        fitted5.apply(w)
    with pytest.raises(ValueError, match="forces: this Feedforward has no force taps"):
        fitted.apply(w, w)
    with pytest.raises(pl.ShapeError, match="forces: expected shape \\(30, 3\\) like w, got \\(29, 3\\)"):
        fitted5.apply(w, w[:29])
    with pytest.raises(pl.ShapeError, match="current: expected 3 joints"):
        fitted5.apply(w, w, current=np.zeros((30, 2)))
    stream = fitted5.stream()
    with pytest.raises(ValueError, match="forces_k: expected the predicted joint forces \\(N m\\) alongside the positions for the n_f = 3"):
        stream.step(np.zeros(3))
    with pytest.raises(ValueError, match="forces: expected the predicted joint forces"):
        stream.process(w)
    with pytest.raises(pl.ShapeError, match="forces: expected shape \\(30, 3\\) like chunk, got \\(29, 3\\)"):
        stream.process(w, w[:29])
    with pytest.raises(pl.ShapeError, match="forces_k: expected 3 values"):
        stream.step(np.zeros(3), np.zeros(2))
    with pytest.raises(pl.ShapeError, match="current: expected 0 rows, one per command this call completes, got 1"):
        stream.step(np.zeros(3), np.zeros(3), current=np.zeros(3))  # the lookahead is still filling
    with pytest.raises(pl.ShapeError, match="current: expected 12 rows, one per command this call completes, got 30"):
        stream.process(w, w, current=w)
    assert stream.state.count == 0  # failed calls change nothing
    plain = fitted.stream()
    with pytest.raises(ValueError, match="forces_k: this filter has no force taps \\(n_f = 0\\)"):
        plain.step(np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="current: this filter has no force taps \\(n_f = 0\\)"):
        plain.process(w, current=w)
