"""direction="held": the reversal taps read the joint's direction of motion held through its stops."""

import json

import numpy as np
import pytest
from chunked_stream import streamed
from hypothesis import given, settings
from hypothesis import strategies as st

import pathlearn as pl
from pathlearn.feedforward import DIRECTIONS, Feedforward
from pathlearn.feedforward.filter import _directions, _reversal_regressors
from pathlearn.identification import JointModels

DT = 0.008


def _model(n_t, stride=2):
    n = len(n_t)
    return JointModels(dt=stride * DT, command_dt=DT, n_t=tuple(n_t), g=tuple(np.ones(1) for _ in n_t), g0=np.zeros(n), noise_std=np.zeros(n))


def _stop_and_go(n_joints=2, seed=0):
    """Per joint: rest, a move, a stop of 40 samples, a move on the same way, a move back, rest."""
    rng = np.random.default_rng(seed)
    pieces = []
    for _ in range(n_joints):
        a, b, c = rng.uniform(0.05, 0.2, 3)
        ramp = 0.5 - 0.5 * np.cos(np.linspace(0, np.pi, 60))
        x = np.concatenate([np.zeros(30), a * ramp, np.full(40, a), a + b * ramp, a + b - c * ramp, np.full(30, a + b - c)])
        pieces.append(x)
    return np.stack(pieces, axis=1)


def test_held_directions_by_hand():
    # v_r such that a central difference above 0.1 rad counts as motion (rscale = 1 / 0.1)
    w = np.array([0.0, 0.0, 0.3, 0.6, 0.6, 0.6, 0.62, 0.6, 0.3, 0.0, 0.0])[:, None]
    # central differences (held ends): 0, .3, .6, .3, 0, .02, 0, -.32, -.6, -.3, 0
    expected = np.array([0, 1, 1, 1, 1, 1, 1, -1, -1, -1, -1], float)[:, None]
    np.testing.assert_array_equal(_directions(w, 10.0), expected)
    # before the first motion: 0; a joint that never moves: 0 throughout
    np.testing.assert_array_equal(_directions(np.zeros((5, 1)), 10.0), np.zeros((5, 1)))


def test_held_regressors_are_the_directions_at_the_taps():
    w = _stop_and_go(1)[:, 0]
    scale = 1.0 / (2 * DT * 0.002)
    taps = np.array([4, 2, 0, -2])
    reg = _reversal_regressors(w, taps, 1, scale, held=True)
    d = _directions(w[:, None], scale)[:, 0]
    k = np.arange(w.size)

    def at(t):
        return np.where(t < 0, 0.0, d[np.clip(t, 0, w.size - 1)])

    for i, tap in enumerate(taps):
        np.testing.assert_allclose(reg[:, i], (at(k + tap - 1) + at(k + tap) + at(k + tap + 1)) / 3, atol=1e-15)


@pytest.fixture(scope="module")
def fitted_held():
    model = _model([1, 0, 2])
    w = _stop_and_go(3)
    u = w + 1e-3 * _directions(np.roll(w, -5, axis=0), 1.0 / (2 * DT * 0.002))
    return Feedforward(n_w=4, prior="model", n_r=5, direction="held").fit(w, u, model=model)


def test_a_stop_adds_nothing_with_held_directions(fitted_held):
    # from after the start through the stop and the move on the same way, up to the move back,
    # the taps all see the same direction: the transient taps add nothing and the commands are
    # those of eq. (4); with "speed" the stop is half a reversal
    w = _stop_and_go(3, seed=1)
    eq4 = np.asarray(Feedforward.from_coefficients(fitted_held.r_, n_t=fitted_held.n_t_, stride=2, command_dt=DT).apply(w))
    assert fitted_held.lookahead_ < 20 and -fitted_held.reversal_offsets_.min() < 20
    stop = slice(30 + 20, 30 + 60 + 40 + 60 - 20)
    np.testing.assert_allclose(np.asarray(fitted_held.apply(w))[stop], eq4[stop], rtol=0, atol=1e-15)
    speed = Feedforward.from_coefficients(fitted_held.r_, n_t=fitted_held.n_t_, stride=2, command_dt=DT, r_r=fitted_held.r_r_, direction="speed")
    assert np.abs(np.asarray(speed.apply(w))[stop] - eq4[stop]).max() > 1e-6


def test_speed_is_the_default_and_unchanged(fitted_held):
    w = _stop_and_go(3, seed=2)
    kw = dict(n_t=fitted_held.n_t_, stride=2, command_dt=DT, r_r=fitted_held.r_r_)
    np.testing.assert_array_equal(
        Feedforward.from_coefficients(fitted_held.r_, **kw).apply(w), Feedforward.from_coefficients(fitted_held.r_, direction="speed", **kw).apply(w)
    )
    assert Feedforward().direction == "speed" and DIRECTIONS == ("speed", "held")


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 120), cuts=st.lists(st.integers(0, 120), max_size=6), singles=st.integers(0, 12), seed=st.integers(0, 2**16), rest=st.integers(0, 30))
def test_streaming_with_held_directions_equals_offline_for_any_split(fitted_held, n, cuts, singles, seed, rest):
    rng = np.random.default_rng(seed)
    w = rng.standard_normal((n, 3)).cumsum(axis=0) * 1e-3
    w[rng.integers(0, n) :] = w[-1]  # a stop to the end
    w[: min(rest, n)] = w[min(rest, n - 1)]  # and at rest before the start
    np.testing.assert_array_equal(streamed(fitted_held, w, cuts, singles), fitted_held.apply(w))


def test_stream_state_holds_the_directions(fitted_held):
    stream = fitted_held.stream()
    w = _stop_and_go(3)
    for k in range(60):
        stream.step(w[k])
    state = stream.state
    assert state.directions is not None and state.directions.shape == state.buffer.shape
    assert not state.directions.flags.writeable
    np.testing.assert_array_equal(state.directions[58 % state.buffer.shape[0]], _directions(w[:60], fitted_held._reversal()[2])[58])
    assert Feedforward.from_coefficients(fitted_held.r_, n_t=fitted_held.n_t_, stride=2, command_dt=DT, r_r=fitted_held.r_r_).stream().state.directions is None


def test_save_load_keeps_the_direction(tmp_path, fitted_held):
    loaded = Feedforward.load(fitted_held.save(tmp_path / "ff"))
    assert loaded.direction == "held"
    w = _stop_and_go(3, seed=3)
    np.testing.assert_array_equal(loaded.apply(w), fitted_held.apply(w))
    with np.load(tmp_path / "ff.npz", allow_pickle=False) as data:
        meta = json.loads(str(data["metadata"]))
    assert meta["direction"] == "held" and meta["format_version"] == 4


def test_files_without_a_direction_load_as_speed(tmp_path, fitted_held):
    from pathlearn import _npzfile

    path = fitted_held.save(tmp_path / "ff")
    meta, arrays = _npzfile.read(path, "pathlearn.Feedforward", (4,))[1:]
    del meta["direction"]
    _npzfile.write(tmp_path / "old", meta, dict(arrays))
    assert Feedforward.load(tmp_path / "old.npz").direction == "speed"


def test_the_fit_recovers_held_direction_taps():
    # learned commands = path + a zero-sum combination of the held directions at the taps: the
    # fit with direction="held" finds it and carries it to another path, "speed" cannot
    from pathlearn.feedforward.filter import _dense_reversal, _reversal_offsets

    model = _model([1])
    v_r, n_r = 0.002, 5
    c = 2e-4 * np.array([1.0, 2.0, -0.5, -1.0, 0.0])
    c[-1] = -c[:-1].sum()
    taps = _reversal_offsets(model.n_t, 2, n_r)[0][0]

    def target(w):
        return w + (_reversal_regressors(w[:, 0], taps, 2, 1.0 / (2 * DT * v_r), held=True) @ c)[:, None]

    w = np.concatenate([_stop_and_go(1, seed=s) for s in (4, 5, 6)])
    ff = Feedforward(n_w=3, n_r=n_r, direction="held").fit(w, target(w), model=model)
    np.testing.assert_allclose(ff.r_r_[0], _dense_reversal(c, 2), atol=2e-6)
    other = _stop_and_go(1, seed=7)
    np.testing.assert_allclose(np.asarray(ff.apply(other)), target(other), atol=1e-5)
    speed = Feedforward(n_w=3, n_r=n_r).fit(w, target(w), model=model)
    assert np.abs(np.asarray(speed.apply(other)) - target(other)).max() > 1e-5


def test_bad_direction():
    with pytest.raises(ValueError, match="direction: expected one of \\('speed', 'held'\\), got 'sign'"):
        Feedforward(n_w=3, n_r=3, direction="sign").fit(_stop_and_go(), _stop_and_go(), model=_model([1, 1]))
    with pytest.raises(ValueError, match="direction: expected one of"):
        Feedforward.from_coefficients(np.ones((1, 2)), n_t=(1,), stride=2, command_dt=DT, direction="sign")
    assert pl.Feedforward(direction="held").direction == "held"
