"""learn_path(..., sensor=): learning the true error a laser tracker sees on the simulated r3."""

from __future__ import annotations

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.reports import experiments as ex

OFFSET = 0.37  # s, the tracker's clock at the run's start


@pytest.fixture(scope="module")
def r3():
    robot = pl.sim.ManutecR3(seed=0)
    run = robot.execute(pl.training_motion(robot, period=0.016, seed=0))
    model = pl.identify(run.command, run.measured, dt=run.dt, period=0.016)
    q = ex.joint_path(robot, ex.TABLE1_PATH, 375)[1]
    return robot, model, q


@pytest.fixture(scope="module")
def learned(r3):
    robot, model, q = r3
    tracker = pl.sim.LaserTracker(robot.kinematics, seed=1, clock_offset=OFFSET, clock_drift=100e-6)
    return pl.learn_path(robot, q, model, iterations=10, patience=None, progress=False, sensor=tracker)


def _true_mm(robot, q, run) -> float:
    return pl.metrics.path_errors(robot.kinematics, q, run.true).pose_mean * 1e3


def test_the_tracker_learns_the_true_error_that_the_encoders_miss(r3, learned):
    robot, model, q = r3
    encoders = pl.learn_path(robot, q, model, iterations=10, patience=None, progress=False)
    by_encoders, by_tracker = _true_mm(robot, q, encoders.best_run), _true_mm(robot, q, learned.best_run)
    assert by_encoders > 0.9  # the gear sag the encoders cannot see (about 1.07 mm)
    assert by_tracker < 0.05  # measured 0.024 mm
    # the encoders now read the deflection that the commands compensate: about 1 mm
    assert learned.history[learned.best_iteration].encoder_cartesian.pose_mean > 0.9e-3


def test_the_history_tells_the_sensed_and_the_encoder_errors(r3, learned):
    robot, _, q = r3
    assert learned.sensed and len(learned.measurements) == len(learned.runs) == len(learned.history)
    for it, run in zip(learned.history, learned.runs):
        assert it.alignment is not None and abs(it.alignment.offset - OFFSET) < 5e-4
        # the sensed error is the true one, to the tracker's noise and the alignment
        assert abs(it.cartesian.pose_mean - pl.metrics.path_errors(robot.kinematics, q, run.true).pose_mean) < 3e-5
        encoders = pl.metrics.path_errors(robot.kinematics, q, run.measured)
        np.testing.assert_array_equal(it.encoder_cartesian.pose, encoders.pose)
    crit = [it.criterion for it in learned.history]
    assert learned.history[learned.best_iteration].criterion == min(crit)


def test_acceptance_compares_what_the_sensor_saw_of_the_tcp_and_the_wrists_encoders(r3, learned):
    # the criterion written out from the history: 3 mean(d²) / s² over the TCP distances the
    # sensor saw (s its noise per row) and the encoders' mean(e_j²) / noise_j² of the wrist
    robot, model, q = r3
    for it, run, m in zip(learned.history, learned.runs, learned.measurements):
        a = it.alignment
        per_row = a.residual_std / np.sqrt(max(m.n_samples / a.n_valid, 1.0))
        wrist = (np.asarray(q) - np.asarray(run.measured))[:, 3:]
        expected = 3 * np.mean(it.cartesian.pose**2) / per_row**2 + np.sum(np.mean(wrist**2, axis=0) / np.asarray(model.noise_std)[3:] ** 2)
        assert it.criterion == pytest.approx(expected, rel=1e-9)
    # so the best run is the one whose sensed TCP is closest to the path, the wrist's errors aside
    best = learned.history[learned.best_iteration]
    assert best.cartesian.pose_mean <= 1.2 * min(it.cartesian.pose_mean for it in learned.history)


def test_a_result_learned_with_a_sensor_round_trips(tmp_path, learned):
    back = pl.LearnResult.load(learned.save(tmp_path / "sensed"))
    assert back.sensed
    for a, b in zip(learned.measurements, back.measurements):
        np.testing.assert_array_equal(b.time, a.time)
        np.testing.assert_array_equal(b.position, a.position)
    for a, b in zip(learned.history, back.history):
        np.testing.assert_array_equal(b.encoder_cartesian.pose, a.encoder_cartesian.pose)
        np.testing.assert_array_equal(b.alignment.position, a.alignment.position)
        np.testing.assert_array_equal(b.alignment.valid, a.alignment.valid)
        assert (b.alignment.offset, b.alignment.drift, b.alignment.residual_std) == (a.alignment.offset, a.alignment.drift, a.alignment.residual_std)


def test_a_sensor_that_fails_keeps_the_runs_it_measured(r3):
    robot, model, q = r3
    tracker = pl.sim.LaserTracker(robot.kinematics, seed=2)

    class Flaky:
        calls = 0

        def measure(self, run):
            Flaky.calls += 1
            if Flaky.calls == 3:
                raise OSError("the tracker lost its connection")
            return tracker.measure(run)

    with pytest.raises(OSError, match="lost its connection") as info:
        pl.learn_path(robot, q, model, iterations=5, progress=False, sensor=Flaky())
    partial = info.value.learned
    assert len(partial.runs) == len(partial.history) == len(partial.measurements) == 2


class _NotAMeasurement:
    def measure(self, run):
        return {"time": [0.0, 1.0]}


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"sensor": object()}, TypeError, r"sensor: expected a pathlearn.TcpSensor .*, got object"),
        ({"sensor": _NotAMeasurement()}, TypeError, r"sensor: measure\(\) returned dict, expected a pathlearn.TcpMeasurement"),
        ({"sensed_joints": (0, 1)}, ValueError, r"sensed_joints: only meaningful with a sensor"),
        ({"sensor": "tracker", "sensed_joints": (0, 7)}, ValueError, r"sensed_joints: expected joints among 0..5, got \(0, 7\)"),
        ({"sensor": "tracker", "sensor_bandwidth": 100.0}, ValueError, r"sensor_bandwidth: expected a frequency below the Nyquist frequency 62.5 Hz"),
        ({"sensor": "tracker", "sensor_bandwidth": -1.0}, ValueError, r"sensor_bandwidth: expected"),
    ],
)
def test_bad_sensor_arguments(r3, kwargs, error, match):
    robot, model, q = r3
    if kwargs.get("sensor") == "tracker":
        kwargs = {**kwargs, "sensor": pl.sim.LaserTracker(robot.kinematics)}
    with pytest.raises(error, match=match):
        pl.learn_path(robot, q, model, iterations=1, progress=False, **kwargs)


def test_a_robot_without_kinematics_cannot_learn_from_a_sensor():
    plant = pl.sim.LinearPlant.second_order([30.0] * 6, [0.7] * 6, n_t=[1] * 6)
    model = pl.JointModels(dt=0.008, command_dt=0.008, n_t=(1,) * 6, g=([1.0],) * 6, g0=[0.0] * 6, noise_std=[1e-5] * 6)
    q = np.zeros((50, 6))
    with pytest.raises(ValueError, match=r"kinematics: learning from a sensor needs the robot's kinematics"):
        pl.learn_path(plant, q, model, iterations=1, progress=False, sensor=pl.sim.LaserTracker(pl.kinematics.manutec_r3_kinematics()))
