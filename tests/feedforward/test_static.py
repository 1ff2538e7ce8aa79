"""Feedforward(static="gravity"): the pose-dependent static term (gravity through elastic gears)."""

import json

import numpy as np
import pytest
from chunked_stream import streamed
from hypothesis import given, settings
from hypothesis import strategies as st

import pathlearn as pl
from pathlearn.feedforward import FORMAT_VERSION, Feedforward
from pathlearn.identification import JointModels
from pathlearn.kinematics import gravity_parameters, gravity_regressor

DT = 0.008
N_T = (1, 2, 1, 2, 1, 2)


def _model(stride=2, n_joints=6):
    g = tuple(np.array([0.2, 0.5, 0.3]) for _ in range(n_joints))
    return JointModels(dt=stride * DT, command_dt=DT, n_t=N_T[:n_joints], g=g, g0=np.zeros(n_joints), noise_std=np.zeros(n_joints))


def _motion(n=900, seed=0, amplitude=0.4, rest=40):
    """A smooth motion of every joint around the r3's home (sums of sines, at rest at both ends)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n - 2 * rest) * DT
    w = np.tile(pl.kinematics.MANUTEC_R3_HOME, (n, 1))
    window = np.sin(np.pi * t / t[-1]) ** 2
    for j in range(6):
        f = rng.uniform(0.1, 0.8, 3)
        w[rest : n - rest, j] += amplitude * window * sum(np.sin(2 * np.pi * fi * t + rng.uniform(0, 6)) for fi in f) / 3
    return w


@pytest.fixture(scope="module")
def kin():
    return pl.kinematics.manutec_r3_kinematics()


@pytest.fixture(scope="module")
def theta_true():
    """Gear deflection coefficients -pi / k of an r3-like arm: the r3's 15 kg payload on link 6,
    stiffnesses of 350, 350 and 200 kN m/rad on joints 1-3, 50 kN m/rad on the wrist."""
    masses = np.array([1.0, 56.5, 26.4, 28.7, 5.2, 15.5])
    coms = np.array([[0, 0, 0], [-0.35, 0.0, 0.17], [0.0, -0.06, 0.03], [0, 0, -0.1], [0, 0.02, 0], [-0.1, -0.1, 0.25]])
    stiffness = np.array([3.5e5, 3.5e5, 2e5, 5e4, 5e4, 5e4])
    return -np.outer(1.0 / stiffness, gravity_parameters(masses, coms))


def _commands(kin, w, theta, offset, model):
    """w + a known eq. (4) part + the static term Y(w) theta + offset, per joint."""
    shift = np.minimum(np.arange(w.shape[0])[:, None] + model.stride * (np.asarray(model.n_t) + 1), w.shape[0] - 1)
    filt = 0.3 * (w[shift, np.arange(6)] - w)
    return w + filt + np.einsum("njc,jc->nj", gravity_regressor(kin, w), theta) + offset


def test_static_term_recovers_a_known_static_offset_on_a_path_it_was_not_fitted_on(kin, theta_true):
    model = _model()
    offset = np.array([0.0, 2e-4, -1e-4, 0.0, 5e-5, 0.0])
    w = _motion(seed=1)
    u = _commands(kin, w, theta_true, offset, model)
    w0, u0 = w.copy(), u.copy()
    ff = Feedforward(n_w=3, static="gravity").fit(w, u, model=model, kinematics=kin)
    np.testing.assert_array_equal(w, w0)
    np.testing.assert_array_equal(u, u0)
    static = np.einsum("njc,jc->nj", gravity_regressor(kin, w), theta_true) + offset
    assert np.abs(static).max() > 1e-3  # a static part of the r3's size (mrad)
    other = _motion(seed=7, amplitude=0.5)  # another path, wider
    truth = _commands(kin, other, theta_true, offset, model)
    np.testing.assert_allclose(np.asarray(ff.apply(other)), truth, rtol=0, atol=2e-6)
    # without the static term the same filter cannot follow it
    plain = Feedforward(n_w=3).fit(w, u, model=model)
    assert np.abs(np.asarray(plain.apply(other)) - truth).max() > 3e-4
    assert ff.kinematics_ is kin and ff.r_g_.shape == (6, 24) and not ff.r_g_.flags.writeable and not ff.r_0_.flags.writeable


def test_columns_that_vanish_on_a_joint_keep_their_coefficients_at_zero(kin, theta_true):
    model = _model()
    w = _motion(seed=2)
    ff = Feedforward(n_w=3, static="gravity").fit(w, _commands(kin, w, theta_true, 0.0, model), model=model, kinematics=kin)
    for j in range(6):
        assert np.all(ff.r_g_[j, : 4 * j] == 0.0)  # the links before joint j
    assert np.all(ff.r_g_[0] == 0.0)  # joint 1 turns about the vertical: gravity never loads it


def test_apply_is_the_eq4_part_plus_the_static_term_written_out(kin, rng):
    r = rng.uniform(-0.3, 0.3, (6, 3))
    r_g, r_0 = rng.uniform(-1e-5, 1e-5, (6, 24)), rng.uniform(-1e-4, 1e-4, 6)
    ff = Feedforward.from_coefficients(r, n_t=N_T, stride=2, command_dt=DT, r_g=r_g, r_0=r_0, kinematics=kin)
    plain = Feedforward.from_coefficients(r, n_t=N_T, stride=2, command_dt=DT)
    w = _motion(n=200, seed=3)
    expected = np.asarray(plain.apply(w)) + np.einsum("njc,jc->nj", gravity_regressor(kin, w), r_g) + r_0
    np.testing.assert_allclose(np.asarray(ff.apply(w)), expected, rtol=0, atol=1e-15)
    # zero static coefficients give the filter without them, to the bit
    zero = Feedforward.from_coefficients(r, n_t=N_T, stride=2, command_dt=DT, kinematics=kin)
    np.testing.assert_array_equal(zero.apply(w), plain.apply(w))
    assert zero.static == "gravity" and plain.static is None and plain.kinematics_ is None and plain.r_g_.shape == (6, 0)


def test_static_none_is_the_filter_without_the_option_to_the_bit(kin, theta_true):
    model = _model()
    w = _motion(seed=4)
    u = _commands(kin, w, theta_true, 0.0, model)
    a = Feedforward(n_w=4, prior="model", n_r=3).fit(w, u, model=model)
    for static in (None, "none"):
        b = Feedforward(n_w=4, prior="model", n_r=3, static=static, static_prior_std=1.0).fit(w, u, model=model)
        for name in ("r_", "r_r_", "noise_std_", "r_0_"):
            np.testing.assert_array_equal(getattr(b, name), getattr(a, name))
        np.testing.assert_array_equal(b.apply(w), a.apply(w))
        assert b.r_g_.shape == (6, 0) and b.kinematics_ is None


@pytest.fixture(scope="module")
def fitted_static(kin):
    """A static filter with reversal taps and everything non-zero (from its coefficients)."""
    rng = np.random.default_rng(5)
    r_r = rng.uniform(-1e-4, 1e-4, (6, 2 * 4 + 1))
    return Feedforward.from_coefficients(
        rng.uniform(-0.3, 0.3, (6, 4)),
        n_t=N_T,
        stride=2,
        command_dt=DT,
        r_r=r_r,
        reversal_speed=0.01,
        r_g=rng.uniform(-1e-5, 1e-5, (6, 24)),
        r_0=rng.uniform(-1e-4, 1e-4, 6),
        kinematics=kin,
    )


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 90), cuts=st.lists(st.integers(0, 90), max_size=6), singles=st.integers(0, 12), seed=st.integers(0, 2**16))
def test_streaming_with_a_static_term_equals_offline_for_any_split(fitted_static, n, cuts, singles, seed):
    w = pl.kinematics.MANUTEC_R3_HOME + np.random.default_rng(seed).standard_normal((n, 6)).cumsum(axis=0) * 1e-2
    np.testing.assert_array_equal(streamed(fitted_static, w, cuts, singles), fitted_static.apply(w))


def test_stream_state_holds_the_static_term(fitted_static):
    stream = fitted_static.stream()
    w = _motion(n=60, seed=6, rest=5)
    for k in range(stream.lookahead + 1):
        row = stream.step(w[k])
    np.testing.assert_array_equal(row, fitted_static.apply(w)[0])
    state = stream.state
    assert state.static.shape == (stream.lookahead + 1, 6) and not state.static.flags.writeable
    k = stream.lookahead
    expected = (gravity_regressor(fitted_static.kinematics_, w[k]) * fitted_static.r_g_).sum(axis=1) + fitted_static.r_0_
    np.testing.assert_allclose(state.static[k % state.static.shape[0]], expected, rtol=0, atol=1e-15)
    stream.reset()
    assert np.all(stream.state.static == 0.0)
    plain = Feedforward.from_coefficients(np.ones((6, 2)), n_t=N_T, command_dt=DT).stream()
    assert plain.state.static is None


def test_save_load_round_trip_keeps_the_static_term(tmp_path, fitted_static):
    path = fitted_static.save(tmp_path / "ff")
    loaded = Feedforward.load(path)
    for name in ("r_", "r_r_", "r_g_", "r_0_", "gravity_"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(fitted_static, name))
    for name in ("d", "a", "alpha", "theta_offset", "base", "tool_offset", "tool_rotation"):
        np.testing.assert_array_equal(getattr(loaded.kinematics_, name), getattr(fitted_static.kinematics_, name))
    assert (loaded.static, loaded.static_prior_std) == ("gravity", fitted_static.static_prior_std)
    w = _motion(n=150, seed=8)
    np.testing.assert_array_equal(loaded.apply(w), fitted_static.apply(w))
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["metadata"]))
        assert data["static_dh"].shape == (4, 6)
    assert meta["format_version"] == FORMAT_VERSION == 4 and meta["static"] == "gravity" and meta["units"]["r_0"] == "rad"


def test_loads_format_version_3_without_a_static_term(tmp_path):
    ff = Feedforward.from_coefficients(np.full((2, 3), 0.1), n_t=(1, 2), stride=2, command_dt=DT)
    path = ff.save(tmp_path / "ff")
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays.pop("metadata")))
    meta["format_version"] = 3
    for key in ("static", "static_prior_std"):
        del meta[key]
    with path.open("wb") as fh:
        np.savez(fh, metadata=np.array(json.dumps(meta)), **arrays)
    loaded = Feedforward.load(path)
    assert loaded.static is None and loaded.kinematics_ is None and loaded.r_g_.shape == (2, 0)
    w = np.random.default_rng(0).standard_normal((40, 2))
    np.testing.assert_array_equal(loaded.apply(w), ff.apply(w))


def test_a_static_file_without_its_kinematics_is_refused(tmp_path, fitted_static):
    path = fitted_static.save(tmp_path / "ff")
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files if k != "static_dh"}
    with path.open("wb") as fh:
        np.savez(fh, **arrays)
    with pytest.raises(pl.FormatError, match="the key 'static_dh' is missing"):
        Feedforward.load(path)


def test_static_with_prior_runs_fits_the_runs_with_their_static_term(kin, theta_true):
    # the runs' pairs (measured, command) carry the static term too; joint 4 never moves on the
    # path and takes its position taps from the runs' fit, which must not absorb the static part
    model = _model()
    w = _motion(seed=9)
    w[:, 3] = 0.2
    u = _commands(kin, w, theta_true, 0.0, model)
    x = _motion(seed=10, amplitude=0.3)
    run = pl.Run(dt=DT, command=_commands(kin, x, theta_true, 0.0, model), measured=x)
    ff = Feedforward(n_w=3, prior="model", static="gravity").fit(w, u, model=model, kinematics=kin, prior_runs=run)
    np.testing.assert_allclose(ff.r_[3], [0.3, 0.0, 0.0], atol=1e-4)


@pytest.mark.parametrize(
    "kwargs, fit_kwargs, error, match",
    [
        (dict(static="wind"), {}, ValueError, "static: expected None, 'auto' or one of \\('none', 'gravity'\\), got 'wind'"),
        (dict(static="gravity"), {}, ValueError, "kinematics: static='gravity' needs the arm's kinematics for its gravity regressor"),
        (dict(static=None), dict(kinematics="kin"), ValueError, "kinematics: this Feedforward has no static term \\(static=None\\), so it takes no kinematics"),
        (dict(static="gravity"), dict(kinematics="arm"), TypeError, "kinematics: expected a pathlearn.kinematics.Kinematics"),
        (dict(static="gravity", static_prior_std=0.0), dict(kinematics="kin"), ValueError, "static_prior_std"),
    ],
)
def test_bad_static_hyper_parameters_and_kinematics(kin, kwargs, fit_kwargs, error, match):
    fit_kwargs = {k: (kin if v == "kin" else v) for k, v in fit_kwargs.items()}
    w = _motion(n=120)
    with pytest.raises(error, match=match):
        Feedforward(n_w=2, **kwargs).fit(w, w, model=_model(), **fit_kwargs)


def test_static_needs_six_joints_and_its_coefficients_their_kinematics(kin):
    w = np.zeros((50, 2))
    with pytest.raises(pl.ShapeError, match="kinematics: the static term is for six-joint arms .* 2 joints"):
        Feedforward(n_w=2, static="gravity").fit(w, w, model=_model(n_joints=2), kinematics=kin)
    with pytest.raises(ValueError, match="r_g: a static term needs the kinematics"):
        Feedforward.from_coefficients(np.ones((6, 2)), n_t=N_T, command_dt=DT, r_g=np.zeros((6, 24)))
    with pytest.raises(ValueError, match="r_0: a static term needs the kinematics"):
        Feedforward.from_coefficients(np.ones((6, 2)), n_t=N_T, command_dt=DT, r_0=np.zeros(6))
    with pytest.raises(pl.ShapeError, match="r_g: expected shape \\(6, 24\\)"):
        Feedforward.from_coefficients(np.ones((6, 2)), n_t=N_T, command_dt=DT, r_g=np.zeros((6, 20)), kinematics=kin)
    with pytest.raises(pl.NonFiniteError, match="r_0: joint 2 is nan"):
        Feedforward.from_coefficients(np.ones((6, 2)), n_t=N_T, command_dt=DT, r_0=[0, 0, np.nan, 0, 0, 0], kinematics=kin)


def _learned_result(w, u, *, sensed):
    """A LearnResult whose best commands are ``u`` for the path ``w`` (a measurement attached when ``sensed``)."""
    run = pl.Run(dt=DT, command=u, measured=w)
    it = pl.learning.Iteration(0, True, 1.0, np.zeros(6), np.zeros(6), (), None, None)
    measurements = (pl.TcpMeasurement([0.0, 1.0], np.zeros((2, 3))),) if sensed else ()
    return pl.LearnResult(runs=(run,), history=(it,), best_iteration=0, stop_reason="done", measurements=measurements)


def test_auto_fits_the_static_term_to_commands_learned_from_a_sensor(kin, theta_true):
    model = _model()
    w = _motion()
    u = _commands(kin, w, theta_true, np.zeros(6), model)
    sensed, encoders = _learned_result(w, u, sensed=True), _learned_result(w, u, sensed=False)
    auto = Feedforward(n_w=3).fit(w, sensed, model=model, kinematics=kin)
    explicit = Feedforward(n_w=3, static="gravity").fit(w, u, model=model, kinematics=kin)
    assert auto.static_ == "gravity" and auto.static == "auto"
    np.testing.assert_array_equal(auto.r_g_, explicit.r_g_)
    np.testing.assert_array_equal(auto.r_, explicit.r_)
    # encoder-learned (or plain arrays): no static term, kinematics or not, as the paper
    plain = Feedforward(n_w=3).fit(w, u, model=model)
    for ff in (Feedforward(n_w=3).fit(w, encoders, model=model, kinematics=kin), Feedforward(n_w=3).fit(w, [encoders], model=model)):
        assert ff.static_ == "none" and ff.kinematics_ is None
        np.testing.assert_array_equal(ff.r_, plain.r_)
    with pytest.raises(ValueError, match=r"kinematics: the commands were learned from a sensor, so static='auto' fits the static term.*static='none'"):
        Feedforward(n_w=3).fit(w, sensed, model=model)
    with pytest.raises(ValueError, match=r"static: expected None, 'auto' or one of \('none', 'gravity'\), got 'yes'"):
        Feedforward(n_w=3, static="yes").fit(w, u, model=model)


def _calibration(kin, theta, offset, n_poses=60, seed=4):
    """What a noise-free sensor sees at rest at random poses of the r3 bent by ``Y(q) theta + offset``:
    the encoder TCP minus the link TCP (the static term is the deflection the commands must lead by)."""
    robot = pl.sim.ManutecR3()
    q = pl.sensing.calibration_poses(robot, n_poses, seed=seed)
    bend = np.einsum("njc,jc->nj", gravity_regressor(kin, q), theta) + offset
    return pl.sensing.StaticDeflection(q, kin.position(q) - kin.position(q - bend), np.full(n_poses, 100))


def test_a_calibration_carries_the_static_term_to_poses_the_training_path_never_reached(kin, theta_true):
    model = _model()
    offset = np.array([0.0, 2e-4, -1e-4, 0.0, 0.0, 0.0])
    w = _motion(seed=1, amplitude=0.05)  # one small region around home
    # learned commands are never exact: 5 urad of noise on them (what eq. 4 leaves of a real robot's)
    u = _commands(kin, w, theta_true, offset, model) + 5e-6 * np.random.default_rng(0).standard_normal(w.shape)
    cal = _calibration(kin, theta_true, offset)
    pose = cal.pose.copy()
    ff = Feedforward(n_w=3, static="gravity").fit(w, u, model=model, kinematics=kin, deflection=cal)
    np.testing.assert_array_equal(cal.pose, pose)
    path_only = Feedforward(n_w=3, static="gravity").fit(w, u, model=model, kinematics=kin)
    other = _motion(seed=7, amplitude=0.8)  # far from the training path
    truth = np.asarray(_commands(kin, other, theta_true, offset, model))

    def tcp_miss(ff):
        """m, the largest TCP distance the static term's error puts the links off (joints as commanded)."""
        return np.linalg.norm(kin.position(other) - kin.position(other + np.asarray(ff.apply(other)) - truth), axis=1).max()

    # arm joints to 20 urad (a position-only view of the deflection), the TCP to tens of um at
    # worst; the path alone knows its own region only: half a millimetre off far from it
    np.testing.assert_allclose(np.asarray(ff.apply(other))[:, :3], truth[:, :3], rtol=0, atol=2e-5)
    assert tcp_miss(ff) < 40e-6
    assert tcp_miss(path_only) > 2e-4


def test_deflection_turns_auto_on_and_is_refused_without_a_static_term(kin, theta_true):
    model = _model()
    w = _motion(n=200)
    cal = _calibration(kin, theta_true, np.zeros(6), n_poses=10)
    assert Feedforward(n_w=2).fit(w, w, model=model, kinematics=kin, deflection=cal).static_ == "gravity"
    with pytest.raises(ValueError, match="deflection: a static calibration is for the static term, which this Feedforward has not \\(static='none'\\)"):
        Feedforward(n_w=2, static="none").fit(w, w, model=model, deflection=cal)
    with pytest.raises(TypeError, match="deflection: expected a pathlearn.sensing.StaticDeflection"):
        Feedforward(n_w=2, static="gravity").fit(w, w, model=model, kinematics=kin, deflection=np.zeros((3, 3)))
    with pytest.raises(TypeError, match="deflection\\[1\\]: expected a pathlearn.sensing.StaticDeflection"):
        Feedforward(n_w=2, static="gravity").fit(w, w, model=model, kinematics=kin, deflection=[cal, "file.npz"])
    with pytest.raises(ValueError, match="deflection: expected a StaticDeflection or a non-empty list"):
        Feedforward(n_w=2, static="gravity").fit(w, w, model=model, kinematics=kin, deflection=[])
    five = pl.sensing.StaticDeflection(cal.pose[:, :5], cal.offset, cal.n_samples)
    with pytest.raises(pl.ShapeError, match="deflection: expected poses of 6 joints like the model, got 5"):
        Feedforward(n_w=2, static="gravity").fit(w, w, model=model, kinematics=kin, deflection=five)
