"""The whole method at command periods other than the paper's 8 ms: a 4 ms robot (KUKA RSI's
period) learning at 16 ms, and a 12 ms robot learning at its own period and at 24 ms."""

import warnings

import numpy as np
import pytest

import pathlearn as pl


@pytest.fixture(scope="module", params=[(0.004, 0.016), (0.012, 0.012), (0.012, 0.024)], ids=["4ms-learn16", "12ms-learn12", "12ms-learn24"])
def pipeline(request):
    dt, period = request.param
    robot = pl.sim.ManutecR3(dt=dt, seed=0)
    x, y, z = robot.kinematics.position(robot.home)
    path = pl.paths.circle(center=(x, y + 0.1, z), radius=0.1, speed=0.3, dt=robot.dt)
    q_des = pl.paths.to_joints(path, robot.kinematics, q0=robot.home)
    run = robot.execute(pl.training_motion(robot, period=period))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # a truncated n_g at short periods is fine here
        model = pl.identify(run.command, run.measured, period=period)
    learned = pl.learn_path(robot, q_des, model, iterations=4, progress=False)
    ff = pl.Feedforward(n_w=7).fit(q_des, learned.commands, model=model)
    return robot, path, q_des, run, model, learned, ff


def test_everything_carries_the_robots_period(pipeline):
    robot, path, q_des, run, model, learned, ff = pipeline
    assert q_des.dt == path.dt == robot.dt
    assert run.command.dt == run.measured.dt == robot.dt
    assert model.command_dt == robot.dt and model.stride * robot.dt == pytest.approx(model.dt)
    assert learned.commands.dt == robot.dt and ff.command_dt_ == robot.dt
    assert ff.apply(q_des).dt == robot.dt


def test_learning_and_feedforward_work_at_this_period(pipeline):
    robot, path, q_des, run, model, learned, ff = pipeline
    before = pl.metrics.path_errors(robot.kinematics, q_des, learned.runs[0].measured)
    after = pl.metrics.path_errors(robot.kinematics, q_des, learned.best_run.measured)
    assert after.pose_mean < before.pose_mean / 20
    corrected = robot.execute(pl.learning.within_limits(q_des, ff.apply(q_des), robot.limits, robot.dt)[0])
    with_ff = pl.metrics.path_errors(robot.kinematics, q_des, corrected.measured)
    assert with_ff.pose_mean < before.pose_mean / 10


def test_streaming_equals_offline_at_this_period(pipeline):
    robot, path, q_des, run, model, learned, ff = pipeline
    stream = ff.stream()
    assert stream.lookahead == ff.lookahead_ == max(model.n_t) * model.stride + 7 * model.stride
    streamed = np.concatenate([stream.process(q_des[:37]), *[r[None] for r in map(stream.step, q_des[37:]) if r is not None], stream.flush()])
    np.testing.assert_array_equal(streamed, ff.apply(q_des))


def test_a_series_of_another_period_is_refused(pipeline):
    robot, path, q_des, run, model, learned, ff = pipeline
    other = pl.paths.to_joints(pl.paths.resample(path, 0.008), robot.kinematics, q0=robot.home)
    with pytest.raises(pl.PeriodError, match=f"sampled every 0.008 s, but robot.dt is {robot.dt:g} s"):
        robot.execute(other)
    with pytest.raises(pl.PeriodError, match=f"q_des: sampled every 0.008 s, but robot.dt is {robot.dt:g} s"):
        pl.learn_path(robot, other, model, progress=False)
    with pytest.raises(pl.PeriodError, match=f"w: sampled every 0.008 s, but the filter's command_dt_ is {robot.dt:g} s"):
        ff.apply(other)
    again = pl.paths.to_joints(pl.paths.resample(pl.paths.resample(path, 0.008), robot.dt), robot.kinematics, q0=robot.home)
    np.testing.assert_allclose(again[: q_des.shape[0]], q_des, atol=2e-5)  # resampled twice, cubic: close to the original


def test_the_physics_do_not_depend_on_the_interface_period(pipeline):
    robot, path, q_des, run, model, learned, ff = pipeline
    reference = pl.sim.ManutecR3(seed=0)  # 8 ms
    q8 = pl.paths.to_joints(pl.paths.resample(path, 0.008), reference.kinematics, q0=reference.home)
    e8 = pl.metrics.path_errors(reference.kinematics, q8, reference.execute(q8).measured).pose_mean
    e = pl.metrics.path_errors(robot.kinematics, q_des, learned.runs[0].measured).pose_mean
    # the same circle without learning lags by the same physical time; only the fine
    # interpolation's one command cycle (4 ms less or more) differs: a pose error of about the
    # motion in 80 +- 4 ms
    assert e == pytest.approx(e8 * (1 + (robot.dt - 0.008) / 0.08), rel=0.08)
