import dataclasses

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.identification import JointModels
from pathlearn.sim import LinearPlant

G_TRUE = [np.array([0.05, 0.15, 0.25, 0.22, 0.15, 0.1, 0.05, 0.03]), np.array([0.3, 0.4, 0.2, 0.1])]
N_T = (3, 1)
NOISE, RESOLUTION = 2e-5, 1e-5
FLOOR = np.sqrt(NOISE**2 + RESOLUTION**2 / 12)  # rms of what the encoders add, rad


def _path(n=300, dt=0.008):
    t = np.arange(n) * dt
    s = t / t[-1]
    ramp = 10 * s**3 - 15 * s**4 + 6 * s**5
    return np.stack([0.5 * ramp + 0.02 * np.sin(2 * np.pi * 3 * t) * np.sin(np.pi * s) ** 2, -0.3 * ramp], axis=1)


def _plant(seed=3, **kwargs):
    return LinearPlant(G_TRUE, n_t=N_T, resolution=RESOLUTION, noise_std=NOISE, seed=seed, **kwargs)


def _model_with_error(seed=5, error=0.2):
    """Every tap off by ±20 % (random signs): wrong gain and phase."""
    rng = np.random.default_rng(seed)
    g = tuple(t * (1 + error * rng.choice([-1.0, 1.0], t.size)) for t in G_TRUE)
    return JointModels(dt=0.008, command_dt=0.008, n_t=N_T, g=g, g0=[0.0, 0.0], noise_std=[NOISE, NOISE])


def _rms(x):
    return np.sqrt(np.mean(x**2, axis=0))


@pytest.fixture(scope="module")
def long_run():
    q = _path()
    return q, pl.learn_path(_plant(), q, _model_with_error(), iterations=50, patience=None, progress=False)


def test_20_percent_model_error_converges_to_the_noise_floor(long_run):
    q, res = long_run
    first, best = res.runs[0], res.best_run
    assert np.all(_rms(q - first.measured) > 3e-3)  # mrad-level errors before learning
    assert np.all(_rms(q - best.measured) < 1.2 * FLOOR)  # the encoders' own noise floor
    assert np.all(_rms(q - best.true) < FLOOR)  # the real error is below what the encoders can see
    assert res.n_iterations == 50 and res.stop_reason == "50 iterations done"


def test_20_percent_model_error_does_not_diverge_over_50_iterations(long_run):
    q, res = long_run
    executed = np.array([_rms(q - run.measured) for run in res.runs])
    assert np.all(executed[5:] < 1.5 * FLOOR)  # every trial after the fifth stays at the floor
    assert np.all(_rms(q - res.runs[-1].true) < 1.5 * FLOOR)


def test_result_is_the_best_executed_run(long_run):
    _, res = long_run
    crit = [h.criterion for h in res.history]
    assert res.best_iteration == int(np.argmin(crit))
    assert res.history[res.best_iteration].accepted
    np.testing.assert_array_equal(res.commands, res.runs[res.best_iteration].command)
    assert not res.commands.flags.writeable
    assert len(res.history) == len(res.runs) == 51
    assert res.history[0].update is None and res.history[1].update.step.shape == (2,)
    h = res.history[3]
    np.testing.assert_allclose(h.joint_mean, np.mean(np.abs(q_minus(res, 3)), axis=0))


def q_minus(res, i):
    return _path() - res.runs[i].measured


def test_truncated_identified_model_of_a_lag_plant():
    plant = LinearPlant.second_order([40.0, 20.0], [0.7, 1.0], n_t=[2, 3], resolution=RESOLUTION, noise_std=NOISE, seed=3)
    run = plant.execute(pl.training_motion(plant, seed=1))
    with pytest.warns(UserWarning, match="top of the search"):  # at 8 ms the slow joints need more than 20 taps
        model = pl.identify(run.command, run.measured, dt=run.dt, period=run.dt, max_n_g=20)  # joint 2 badly truncated
    q = _path()
    res = pl.learn_path(plant, q, model, iterations=30, patience=None, progress=False)
    assert np.all(_rms(q - res.best_run.measured) < 1.3 * FLOOR)
    assert np.all(np.array([_rms(q - r.measured) for r in res.runs[5:]]) < 2 * FLOOR)


def test_model_at_twice_the_command_period():
    plant = _plant()
    run = plant.execute(pl.training_motion(plant, period=0.016, seed=2))
    model = pl.identify(run.command, run.measured, dt=run.dt, period=0.016)
    q = _path()
    res = pl.learn_path(plant, q, model, iterations=15, progress=False)
    assert np.all(_rms(q - res.best_run.measured) < 0.01 * _rms(q - res.runs[0].measured))


class _Recorder:
    """A robot wrapper that checks every command it is sent against its limits."""

    def __init__(self, robot):
        self.robot, self.sent = robot, []
        self.n_joints, self.dt, self.limits, self.resolution = robot.n_joints, robot.dt, robot.limits, robot.resolution

    def execute(self, commands):
        self.limits.check(commands, self.dt)
        self.sent.append(np.array(commands))
        return self.robot.execute(commands)


def _peak_acceleration(q, dt=0.008):
    return np.max(np.abs(np.diff(q, n=2, axis=0)), axis=0) / dt**2


def test_tight_acceleration_limits_reduce_the_step_locally_and_are_reported():
    q = _path()
    # unconstrained, the learned commands of joint 0 use 1.47 times the path's peak acceleration
    acc = np.array([1.3 * _peak_acceleration(q)[0], 1000.0])
    robot = _Recorder(_plant(limits=pl.JointLimits([-3.0, -3.0], [3.0, 3.0], [10.0, 10.0], acc)))
    res = pl.learn_path(robot, q, _model_with_error(), iterations=10, progress=False)
    notes = [n for h in res.history for n in h.limited]
    assert sum("for the speed/acceleration limits" in n for n in notes) >= 2
    assert len(robot.sent) == len(res.runs)  # every command sent passed robot.limits.check
    improvement = _rms(q - res.best_run.measured) / _rms(q - res.runs[0].measured)
    assert np.all(improvement < 0.01)


def test_a_joint_with_almost_no_room_does_not_hold_back_the_others():
    q = _path()
    acc = np.array([1000.0, 1.0001 * _peak_acceleration(q)[1]])  # joint 1's path at its limit
    robot = _Recorder(_plant(limits=pl.JointLimits([-3.0, -3.0], [3.0, 3.0], [10.0, 10.0], acc)))
    res = pl.learn_path(robot, q, _model_with_error(), iterations=6, progress=False)
    assert all("joints [1]" in n for h in res.history for n in h.limited)
    improvement = _rms(q - res.best_run.measured) / _rms(q - res.runs[0].measured)
    assert improvement[0] < 0.01 and improvement[1] < 1.0


def test_max_deviation_clamps_and_reports():
    q = _path()
    robot = _Recorder(_plant())
    res = pl.learn_path(robot, q, _model_with_error(), iterations=3, max_deviation=2e-3, progress=False)
    assert any("to max_deviation" in n for h in res.history for n in h.limited)
    for u in robot.sent:
        assert np.max(np.abs(u - q)) <= 2e-3 + 1e-15


def test_position_limits_clamp_and_report():
    q = _path()
    limits = pl.JointLimits([-3.0, q[:, 1].min()], [q[:, 0].max(), 3.0], [10.0, 10.0], [1000.0, 1000.0])  # q touches them
    robot = _Recorder(_plant(limits=limits))
    res = pl.learn_path(robot, q, _model_with_error(), iterations=3, progress=False)
    assert any("to the position limits" in n for h in res.history for n in h.limited)


def test_stops_when_the_error_stops_falling():
    res = pl.learn_path(_plant(), _path(), _model_with_error(), iterations=60, patience=3, progress=False)
    assert res.n_iterations < 60 and ("stopped falling" in res.stop_reason or "step fell below" in res.stop_reason)


class _Planar:
    """Two-link planar arm, links of 1 m: TCP position for joint angles (n, 2) -> (n, 3) m."""

    def position(self, q):
        q = np.asarray(q)
        x = np.cos(q[:, 0]) + np.cos(q[:, 0] + q[:, 1])
        y = np.sin(q[:, 0]) + np.sin(q[:, 0] + q[:, 1])
        return np.stack([x, y, np.zeros_like(x)], axis=1)


def test_cartesian_errors_in_the_history():
    q = _path()
    res = pl.learn_path(_plant(), q, _model_with_error(), iterations=2, kinematics=_Planar(), progress=False)
    first = res.history[0].cartesian
    expected = pl.metrics.path_errors(_Planar(), q, res.runs[0].measured)
    assert first.pose_mean == pytest.approx(expected.pose_mean)
    assert res.history[-1].cartesian.pose_mean < 0.1 * first.pose_mean
    assert pl.learn_path(_plant(), q, _model_with_error(), iterations=1, progress=False).history[0].cartesian is None


def test_inputs_are_not_modified():
    q = _path()
    before = q.copy()
    pl.learn_path(_plant(), q, _model_with_error(), iterations=2, progress=False)
    np.testing.assert_array_equal(q, before)


@pytest.mark.parametrize(
    "change, error, match",
    [
        ({"q_des": _path() * 10}, pl.LimitError, "q_des: sample"),
        ({"q_des": _path()[:, :1]}, pl.ShapeError, "q_des: expected 2 joints"),
        ({"q_des": _path()[:4]}, pl.ShapeError, "q_des: expected at least 5 samples"),
        ({"q_des": np.full((300, 2), np.nan)}, pl.NonFiniteError, "q_des: sample 0"),
        ({"model": "model"}, TypeError, "model: expected JointModels"),
        ({"robot": object()}, TypeError, "robot: expected a PositionControlledRobot"),
        ({"iterations": -1}, ValueError, "iterations: expected an integer >= 0"),
        ({"max_deviation": 0.0}, ValueError, "max_deviation: expected positive values"),
        ({"patience": 0}, ValueError, "patience: expected an integer >= 1"),
        ({"q_cutoff": 80.0}, ValueError, "q_cutoff: expected a frequency below the Nyquist frequency"),
    ],
)
def test_bad_arguments(change, error, match):
    args = {"robot": _plant(), "q_des": _path(), "model": _model_with_error(), **change}
    with pytest.raises(error, match=match):
        pl.learn_path(args.pop("robot"), args.pop("q_des"), args.pop("model"), progress=False, **args)


def test_model_must_fit_the_robot():
    q = _path()
    one_joint = JointModels(dt=0.008, command_dt=0.008, n_t=(1,), g=(np.ones(2),), g0=[0.0], noise_std=[NOISE])
    with pytest.raises(pl.ShapeError, match="model: expected a model of 2 joints"):
        pl.learn_path(_plant(), q, one_joint, progress=False)
    other_robot = JointModels(dt=0.012, command_dt=0.004, n_t=(1, 1), g=(np.ones(2), np.ones(2)), g0=[0.0, 0.0], noise_std=[NOISE, NOISE])
    with pytest.raises(ValueError, match="model: identified from commands every 0.004 s, but robot.dt is 0.008 s"):
        pl.learn_path(_plant(), q, other_robot, progress=False)


def _high_band_share(correction, dt, cutoff):
    """Share of the correction's energy (all joints) above ``cutoff`` Hz."""
    spectrum = np.abs(np.fft.rfft(correction - correction.mean(axis=0), axis=0)) ** 2
    f = np.fft.rfftfreq(correction.shape[0], dt)
    return spectrum[f > cutoff].sum() / spectrum.sum()


def test_q_filter_removes_the_correction_above_its_cutoff():
    q = _path()
    plain = pl.learn_path(_plant(), q, _model_with_error(), iterations=4, patience=None, progress=False)
    filtered = pl.learn_path(_plant(), q, _model_with_error(), iterations=4, patience=None, q_cutoff=2.0, progress=False)
    share_plain = _high_band_share(np.asarray(plain.runs[1].command - q), 0.008, 2.5)
    share_filtered = _high_band_share(np.asarray(filtered.runs[1].command - q), 0.008, 2.5)
    # the correction of the path's 3 Hz wiggle is half of its energy; a 2 Hz Q-filter removes it
    assert share_plain > 0.3
    assert share_filtered < 0.1 * share_plain
    assert filtered.history[-1].joint_mean.max() > plain.history[-1].joint_mean.max()  # the price: less accuracy


class _Truncating:
    """A robot adapter whose runs miss their last sample, or come at the wrong period."""

    def __init__(self, robot, *, drop=1, dt=None):
        self.robot, self.drop, self.run_dt = robot, drop, dt
        self.n_joints, self.dt, self.limits, self.resolution = robot.n_joints, robot.dt, robot.limits, robot.resolution

    def execute(self, commands):
        run = self.robot.execute(commands)
        end = run.n_samples - self.drop
        return pl.Run(dt=self.run_dt or run.dt, command=np.asarray(run.command)[:end], measured=np.asarray(run.measured)[:end])


def test_runs_that_do_not_fit_the_commands_name_the_robot():
    q = _path()
    with pytest.raises(pl.ShapeError, match=r"robot _Truncating: execute\(\) returned measured of shape \(299, 2\) for commands of shape \(300, 2\)"):
        pl.learn_path(_Truncating(_plant()), q, _model_with_error(), progress=False)
    with pytest.raises(pl.PeriodError, match=r"robot _Truncating: execute\(\) returned a run sampled every 0.004 s, but robot.dt is 0.008 s"):
        pl.learn_path(_Truncating(_plant(), drop=0, dt=0.004), q, _model_with_error(), progress=False)


def test_periods_and_kinematics_are_checked():
    q = pl.TimeSeries(_path(), dt=0.004)
    with pytest.raises(pl.PeriodError, match="q_des: sampled every 0.004 s, but robot.dt is 0.008 s"):
        pl.learn_path(_plant(), q, _model_with_error(), progress=False)
    with pytest.raises(TypeError, match="kinematics: expected a pathlearn.kinematics.Kinematics .*, got str"):
        pl.learn_path(_plant(), _path(), _model_with_error(), kinematics="wrong", progress=False)
    learned = pl.learn_path(_plant(), pl.TimeSeries(_path(), dt=0.008), _model_with_error(), iterations=1, progress=False)
    assert learned.commands.dt == 0.008  # the learned commands carry the robot's period


def test_an_interruption_after_some_runs_carries_them():
    plant, calls = _plant(), []
    original = plant.execute

    def execute(commands):
        calls.append(1)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return original(commands)

    plant.execute = execute
    with pytest.raises(KeyboardInterrupt) as info:
        pl.learn_path(plant, _path(), _model_with_error(), iterations=10, progress=False)
    kept = info.value.learned
    assert len(kept.runs) == len(kept.history) == 3 and kept.stop_reason == "stopped: KeyboardInterrupt: "
    assert kept.history[kept.best_iteration].criterion == min(h.criterion for h in kept.history)


def test_a_model_that_cannot_correct_a_joint_is_refined_from_the_runs():
    # joint 0's model has a zero at 3 Hz, the frequency of the path's wiggle: its inverse asks
    # for huge corrections there (before refinement from the runs, it stalled at 140x the floor)
    notched = JointModels(dt=0.008, command_dt=0.008, n_t=N_T, g=(np.r_[0.5, np.zeros(20), 0.5], G_TRUE[1]), g0=[0.0, 0.0], noise_std=[NOISE, NOISE])
    q = _path()
    robot = _Recorder(_plant())
    res = pl.learn_path(robot, q, notched, iterations=10, progress=False)
    assert np.all(_rms(q - res.best_run.measured) < 1.3 * FLOOR)
    acts = [(h.index, a) for h in res.history for a in h.actions]
    assert acts and acts[0][1].startswith("joint 0 stalled at") and "model refined from runs 0-" in acts[0][1]
    assert all(not h.actions for h in res.history[: acts[0][0]])
    assert res.best_iteration == int(np.argmin([h.criterion for h in res.history]))  # never worse than the best run
    assert len(robot.sent) == len(res.runs) and res.speed_scale == 1.0


def test_a_joint_at_its_noise_level_is_left_alone(long_run):
    _, res = long_run
    assert all(not h.actions for h in res.history) and res.speed_scale == 1.0 and "noise level" not in res.stop_reason


def test_limits_that_hold_learning_back_give_the_speed_scale_that_frees_it():
    q = pl.TimeSeries(_path(), 0.008)
    acc = np.array([_peak_acceleration(q)[0] / 0.9, 1000.0])  # the path at 90 % of joint 0's acceleration limit
    limits = pl.JointLimits([-3.0, -3.0], [3.0, 3.0], [10.0, 10.0], acc)
    robot = _Recorder(_plant(limits=limits))
    res = pl.learn_path(robot, q, _model_with_error(), iterations=20, progress=False)
    assert _rms(q - res.best_run.measured)[0] > 30 * FLOOR  # stalled far above the floor
    assert 0.5 < res.speed_scale < 1.0
    assert "the joint limits hold the learning back: joint 0 would need" in res.stop_reason and "acceleration limit" in res.stop_reason
    assert f"at speed_scale {res.speed_scale:.3g} (pathlearn.paths.retime" in res.stop_reason
    assert any("joint 0 stalled" in a and "its speed/acceleration limits reduced the last correction" in a for h in res.history for a in h.actions)
    slower = pl.paths.retime(q, res.speed_scale)
    again = pl.learn_path(_Recorder(_plant(limits=limits)), slower, _model_with_error(), iterations=20, progress=False)
    assert np.all(_rms(slower - again.best_run.measured) < 1.3 * FLOOR) and again.speed_scale == 1.0
    assert len(robot.sent) == len(res.runs)  # every command sent passed robot.limits.check


class _Narrower:
    """The simulated r3 behind tighter acceleration limits (a planner's path close to them)."""

    def __init__(self, robot, acceleration):
        self.robot, self.limits = robot, dataclasses.replace(robot.limits, acceleration=acceleration)
        self.n_joints, self.dt, self.resolution, self.kinematics, self.noise_std = robot.n_joints, robot.dt, robot.resolution, robot.kinematics, robot.noise_std

    def execute(self, commands):
        self.limits.check(commands, self.dt)
        return self.robot.execute(commands)


def test_r3_circle_at_73_percent_of_an_acceleration_limit_learns_once_retimed():
    r3 = pl.sim.ManutecR3(seed=0)
    ident = r3.execute(pl.training_motion(r3, period=0.016, seed=0))
    model = pl.identify(ident.command, ident.measured, dt=ident.dt, period=0.016)
    path = pl.paths.circle((0.8, 0.0, 0.8), 0.25, 0.375, plane="horizontal", orientation="downside")
    q0 = np.radians([0.0, 20.0, 70.0, 0.0, 90.0, 0.0])
    q = pl.paths.to_joints(path, r3.kinematics, q0=q0, limits=r3.limits)
    acc = np.array(r3.limits.acceleration)
    acc[1] = _peak_acceleration(q)[1] / 0.73  # joint 1's path at 73 % of its acceleration limit
    robot = _Narrower(r3, acc)
    res = pl.learn_path(robot, q, model, progress=False)
    first, best = res.history[0].cartesian.pose_mean, res.history[res.best_iteration].cartesian.pose_mean
    assert first / best < 100  # the limits hold it back (about 60x, to 0.4 mm)
    assert "the joint limits hold the learning back: joint 1 would need" in res.stop_reason and 0.6 < res.speed_scale < 0.9
    slower = pl.paths.to_joints(pl.paths.retime(path, res.speed_scale), r3.kinematics, q0=q0, limits=robot.limits)
    again = pl.learn_path(robot, slower, model, progress=False)
    floor = r3.resolution / np.sqrt(12)
    moving = np.ptp(slower, axis=0) > 0
    assert np.all(_rms(slower - again.best_run.measured)[moving] < 4 * floor[moving])  # near the encoders' quantization
    # seeds 0-4: 0.018-0.032 mm (0.032 on this one, joint 4 stalling at 3x its noise)
    assert again.speed_scale == 1.0 and again.history[again.best_iteration].cartesian.pose_mean < 0.035e-3
