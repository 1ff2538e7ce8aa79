import json

import numpy as np
import pytest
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
    stream = fitted.stream()
    out = []
    bounds = sorted({min(c, n) for c in cuts} | {0, n})
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        head = min(singles, hi - lo)
        for k in range(lo, lo + head):  # some samples one by one
            row = stream.step(w[k])
            if row is not None:
                out.append(row[None])
        out.append(stream.process(w[lo + head : hi]))
    out.append(stream.flush())
    np.testing.assert_array_equal(np.concatenate(out), fitted.apply(w))
    assert stream.state.count == 0  # flush ends the path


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
    assert vars(ff) == {"n_w": 4, "prior_std": 2.0}  # __init__ stores hyper-parameters only
    for call in (lambda: ff.apply(np.zeros((5, 1))), ff.stream, lambda: ff.save("x")):
        with pytest.raises(pl.NotFittedError, match="not fitted yet"):
            call()
    w = _rich_path()
    assert ff.fit(w, w, model=_model([1])) is ff
    assert not ff.r_.flags.writeable and ff.noise_std_.shape == (1,)


def test_learned_pipeline_corrects_an_untrained_path():
    plant = LinearPlant.second_order([40.0], [0.7], n_t=2, resolution=1e-5, noise_std=2e-5, seed=0)
    run = plant.execute(pl.training_motion(plant, seed=0))
    model = pl.identify(run.command, run.measured, dt=run.dt)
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
        (np.full((1, 3), np.nan), {}, pl.NonFiniteError, "r: element 0 is nan"),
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
