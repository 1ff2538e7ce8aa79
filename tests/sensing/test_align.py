"""Time alignment of a TCP measurement with a run: hand-made exact cases, the simulated r3 with a
realistic tracker, the errors, and the alignment's invariance to the sensor clock's origin."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import pathlearn as pl
from pathlearn.reports import experiments

HOME = pl.kinematics.MANUTEC_R3_HOME
MOVE = np.array([0.4, -0.2, 0.3, 0.5, -0.4, 0.6])  # rad


def plant_run(joint_offset=None):
    """A 6-joint linear plant (no kinematics of its own) making a rest-to-rest move of ``MOVE``
    around the r3's home: 0.3 s at rest, 0.2 s cycloidal ramps, 1.8 s cruise, 0.5 s at rest (3 s
    in all); ``true = measured`` (+ ``joint_offset``, rad)."""
    plant = pl.sim.LinearPlant(np.tile([0.2, 0.5, 0.3], (6, 1)), n_t=2)
    s = pl.paths.cycloidal_profile(1.0, 0.5, 5.0, plant.dt)
    s = np.concatenate([np.zeros(38), s, np.ones(375 - 38 - s.size)])
    run = plant.execute(HOME + s[:, None] * MOVE)
    if joint_offset is None:
        return run
    return pl.Run(dt=run.dt, command=run.command, measured=run.measured, true=np.asarray(run.true) + joint_offset)


@pytest.fixture(scope="module")
def plant():
    return plant_run()


@pytest.fixture(scope="module")
def r3_circle():
    """Table 1's circle at 375 mm/s on the simulated r3 (true TCP about 1 mm off the encoders')."""
    robot = pl.sim.ManutecR3(seed=0)
    _, q = experiments.joint_path(robot, experiments.TABLE1_PATH, 375)
    return robot.kinematics, robot.execute(q)


def clock_error(alignment, tracker, run):
    """(N,) s, the aligned controller time of each row's true sensor time minus the row's time."""
    return alignment.controller_time(tracker.tracker_time(run.time)) - run.time


def test_without_noise_or_deflection_the_clock_and_the_tcp_are_found_exactly(r3_kinematics, plant):
    tracker = pl.sim.LaserTracker(r3_kinematics, latency=0.005, noise_std=0.0, clock_offset=-3.21, clock_drift=-150e-6)
    a = pl.sensing.align(tracker.measure(plant), plant, r3_kinematics)
    # exact but for the difference of the tracker's interpolation (joint space) and the
    # alignment's (Cartesian) between the rows
    assert a.offset == pytest.approx(-3.21, abs=1e-8)
    assert a.drift == pytest.approx(-150e-6, abs=1e-8)
    assert np.abs(clock_error(a, tracker, plant)).max() < 2e-8
    truth = r3_kinematics.position(plant.true)
    np.testing.assert_allclose(a.position[a.valid], truth[a.valid], atol=1e-9)
    assert a.residual_std < 1e-9
    assert a.orientation is None


def test_a_constant_offset_of_the_tcp_does_not_move_the_clock(r3_kinematics, plant):
    # the true TCP 2.7 mm off the encoders' everywhere: the smooth offset takes it up exactly
    tracker = pl.sim.LaserTracker(r3_kinematics, latency=0.002, noise_std=0.0, clock_offset=0.3, clock_drift=200e-6)
    m = tracker.measure(plant)
    shift = np.array([1e-3, -2e-3, 1.5e-3])
    a = pl.sensing.align(pl.TcpMeasurement(time=m.time, position=m.position + shift), plant, r3_kinematics)
    assert np.abs(clock_error(a, tracker, plant)).max() < 2e-8
    truth = r3_kinematics.position(plant.true) + shift
    np.testing.assert_allclose(a.position[a.valid], truth[a.valid], atol=1e-8)


def test_a_pose_dependent_deflection_moves_the_clock_a_little(r3_kinematics):
    # joint offsets of 1-2 mrad: the TCP 2.0-2.1 mm off the encoders', changing with the pose,
    # also during the starts and stops; what the smooth offset and the acceleration term cannot
    # follow there shows as a clock error of 34 us at most (the TCP at up to 0.32 m/s)
    run = plant_run(joint_offset=np.array([1e-3, -2e-3, 1.5e-3, 0.0, 1e-3, 0.0]))
    tracker = pl.sim.LaserTracker(r3_kinematics, latency=0.002, noise_std=0.0, clock_offset=0.3, clock_drift=200e-6)
    a = pl.sensing.align(tracker.measure(run), run, r3_kinematics)
    deflection = np.linalg.norm(r3_kinematics.position(run.true) - r3_kinematics.position(run.measured), axis=1)
    assert 2e-3 < deflection.min() and np.ptp(deflection) > 0.1e-3
    assert np.abs(clock_error(a, tracker, run)).max() < 50e-6


def test_rows_are_valid_where_the_sensor_saw_them(r3_kinematics, plant):
    tracker = pl.sim.LaserTracker(r3_kinematics, latency=0.02, noise_std=0.0, clock_offset=5.0)
    m = tracker.measure(plant)
    gap = (m.time > 5.0 + 1.0) & (m.time < 5.0 + 1.05)  # 50 ms lost around t = 1.0-1.05 s
    m = pl.TcpMeasurement(time=m.time[~gap], position=m.position[~gap])
    a = pl.sensing.align(m, plant, r3_kinematics)
    t = plant.time
    assert not a.valid[t < 0.02].any()  # before the tracker started (latency)
    assert not a.valid[(t > 1.0 + 0.004) & (t < 1.05 - 0.004)].any()  # in the gap
    assert a.valid[(t > 0.03) & (t < 0.99)].all() and a.valid[(t > 1.06) & (t < t[-1])].all()
    assert not a.valid[-1]  # the tracker stopped at the last row: no samples after it
    assert np.isnan(a.position[~a.valid]).all() and np.isfinite(a.position[a.valid]).all()


def test_table1_circle_with_a_realistic_tracker(r3_circle):
    # clock 0.3 s off and 200 ppm fast, 5 ms latency, 1 % dropouts, 15 um noise: the figures of
    # benchmarks/bench_tracker.py for seed 0 (five seeds: 17 us rms, 38 us at most, 6.5 um rms)
    kinematics, run = r3_circle
    tracker = pl.sim.LaserTracker(kinematics, latency=0.005, clock_offset=0.3, clock_drift=200e-6, dropout=0.01, seed=0)
    a = pl.sensing.align(tracker.measure(run), run, kinematics)
    error = clock_error(a, tracker, run)[a.valid]
    assert np.sqrt(np.mean(error**2)) < 30e-6  # 22 us
    assert np.abs(error).max() < 50e-6  # 38 us (0.1 ms is 37 um at 375 mm/s)
    assert a.drift == pytest.approx(200e-6, abs=20e-6)  # 207 ppm
    deviation = a.position[a.valid] - kinematics.position(run.true)[a.valid]
    assert np.sqrt(np.mean(deviation**2)) < 8.5e-6  # 7.1 um; the noise alone 15 / sqrt(8) = 5.3 um
    assert a.residual_std == pytest.approx(15e-6, rel=0.05)
    assert a.n_valid >= 0.97 * run.n_samples  # 97.9 %: the dropouts and the first row


def test_an_offset_of_hours_is_found_and_a_known_drift_is_kept(r3_circle):
    kinematics, run = r3_circle
    tracker = pl.sim.LaserTracker(kinematics, latency=0.002, clock_offset=7201.234, clock_drift=-120e-6, seed=4)
    m = tracker.measure(run)
    a = pl.sensing.align(m, run, kinematics)
    assert np.abs(clock_error(a, tracker, run)[a.valid]).max() < 60e-6  # 36 us
    known = pl.sensing.align(m, run, kinematics, drift=-120e-6)
    assert known.drift == pytest.approx(-120e-6, abs=1e-15)
    assert np.abs(clock_error(known, tracker, run)[known.valid]).max() < 30e-6  # 14 us
    guessed = pl.sensing.align(m, run, kinematics, offset=7201.0, search=0.5)
    assert guessed.offset == pytest.approx(a.offset, abs=1e-9)


def test_a_long_run_with_a_large_drift(r3_kinematics):
    # 120 s of repeated moves, the tracker 500 ppm fast: 60 ms gained over the run, which the
    # coarse search (drift ignored) leaves to the fine fit
    plant = pl.sim.LinearPlant(np.tile([0.2, 0.5, 0.3], (6, 1)), n_t=2)
    move = pl.paths.cycloidal_profile(1.0, 0.5, 5.0, plant.dt)
    s = np.tile(np.concatenate([np.zeros(40), move, np.ones(40), move[::-1]]), 24)
    run = plant.execute(HOME + s[:, None] * MOVE)
    assert run.n_samples * run.dt > 120
    tracker = pl.sim.LaserTracker(r3_kinematics, latency=0.005, clock_offset=0.3, clock_drift=500e-6, dropout=0.01)
    a = pl.sensing.align(tracker.measure(run), run, r3_kinematics)
    assert np.abs(clock_error(a, tracker, run)[a.valid]).max() < 10e-6  # 3 us
    assert a.drift == pytest.approx(500e-6, abs=1e-6)


def test_orientations_are_resampled_at_the_rows(r3_kinematics, plant):
    tracker = pl.sim.LaserTracker(r3_kinematics, noise_std=0.0, orientation=True, orientation_noise_std=1e-4, clock_offset=1.0, seed=2)
    m = tracker.measure(plant)
    a = pl.sensing.align(m, plant, r3_kinematics)
    assert a.orientation.shape == (plant.n_samples, 4)
    assert np.isnan(a.orientation[~a.valid]).all()
    q = a.orientation[a.valid]
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)
    _, R = r3_kinematics.forward(plant.true)
    turn = Rotation.from_quat(q, scalar_first=True) * Rotation.from_matrix(R[a.valid]).inv()
    angle = np.linalg.norm(turn.as_rotvec(), axis=1)
    assert np.sqrt(np.mean(angle**2)) < 1e-4 * np.sqrt(3) / np.sqrt(8) * 1.3  # noise averaged over ~8 samples
    # signs flipped along the measurement change nothing
    flipped = np.where((np.arange(m.n_samples) % 2 == 0)[:, None], m.orientation, -m.orientation)
    b = pl.sensing.align(pl.TcpMeasurement(time=m.time, position=m.position, orientation=flipped), plant, r3_kinematics)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", b.orientation[a.valid], q)), 1.0, atol=1e-12)


@settings(max_examples=15, deadline=None)
@given(shift=st.floats(min_value=-1e4, max_value=1e4, allow_nan=False))
def test_the_alignment_moves_with_the_sensor_clocks_origin_and_nothing_else(shift):
    kinematics = pl.kinematics.manutec_r3_kinematics()
    run = _PLANT
    m = pl.sim.LaserTracker(kinematics, noise_std=15e-6, clock_offset=0.3, dropout=0.02, seed=1).measure(run)
    a = pl.sensing.align(m, run, kinematics)
    b = pl.sensing.align(pl.TcpMeasurement(time=m.time + shift, position=m.position), run, kinematics)
    assert b.offset - a.offset == pytest.approx(shift, abs=1e-8 + 1e-15 * abs(shift))
    assert b.drift == pytest.approx(a.drift, abs=1e-9)
    np.testing.assert_array_equal(a.valid, b.valid)
    np.testing.assert_allclose(b.position[b.valid], a.position[a.valid], atol=1e-9)


_PLANT = plant_run()


def test_inputs_are_left_unchanged(r3_kinematics, plant):
    m = pl.sim.LaserTracker(r3_kinematics, orientation=True, clock_offset=2.0).measure(plant)
    saved = [np.array(x) for x in (m.time, m.position, m.orientation, plant.command, plant.measured, plant.true)]
    pl.sensing.align(m, plant, r3_kinematics)
    for before, after in zip(saved, (m.time, m.position, m.orientation, plant.command, plant.measured, plant.true)):
        np.testing.assert_array_equal(before, after)


def test_a_measurement_outside_the_offset_given_is_refused(r3_kinematics, plant):
    m = pl.sim.LaserTracker(r3_kinematics, clock_offset=100.0).measure(plant)
    with pytest.raises(
        ValueError,
        match=r"measurement: does not overlap the run with the offset given \(offset 50 s, search 1 s\): the run would cover sensor times 49 to 53.992 s, the measurement spans 100.002 to 102.992 s",
    ):
        pl.sensing.align(m, plant, r3_kinematics, offset=50.0)


def test_a_measurement_of_another_motion_is_refused(r3_kinematics, plant):
    t = np.arange(400) * 0.008
    other = HOME + np.clip(t - 1.0, 0, 0.1)[:, None] * MOVE  # a short, sudden move
    run = pl.Run(dt=0.008, command=other, measured=other, true=other)
    m = pl.sim.LaserTracker(r3_kinematics).measure(run)
    with pytest.raises(ValueError, match=r"measurement: its motion does not match the run's \(best correlation of the TCP speeds 0.\d+"):
        pl.sensing.align(m, plant, r3_kinematics)


def test_a_measurement_in_mm_in_another_frame_or_of_a_slower_run_is_refused(r3_kinematics, plant):
    m = pl.sim.LaserTracker(r3_kinematics, noise_std=0.0).measure(plant)
    in_mm = pl.TcpMeasurement(m.time, 1e3 * m.position)
    with pytest.raises(ValueError, match=r"measurement: the sensed TCP moves over \d+.\d+ m, the encoders' TCP over 0.\d+ m: another unit \(mm read as m\?\)"):
        pl.sensing.align(in_mm, plant, r3_kinematics)
    elsewhere = pl.TcpMeasurement(m.time, m.position + [0.3, -0.2, 0.1])  # a tracker not registered in the base frame
    with pytest.raises(ValueError, match=r"measurement: the sensed TCP is 0.374\d* m from the encoders' TCP"):
        pl.sensing.align(elsewhere, plant, r3_kinematics)
    slower = pl.TcpMeasurement(1.3 * m.time, m.position)  # the same motion 30 % slower: another run
    with pytest.raises(ValueError, match=r"measurement: the sensed TCP is 0.\d+ m from the encoders' TCP"):
        pl.sensing.align(slower, plant, r3_kinematics)
    assert abs(pl.sensing.align(m, plant, r3_kinematics).drift) < 1e-5  # the measurement itself is fine


def test_a_measurement_at_rest_is_refused(r3_kinematics, plant):
    still = np.tile(HOME, (300, 1))
    m = pl.sim.LaserTracker(r3_kinematics).measure(pl.Run(dt=0.008, command=still, measured=still, true=still))
    with pytest.raises(ValueError, match=r"measurement: the TCP it saw does not move"):
        pl.sensing.align(m, plant, r3_kinematics)
    with pytest.raises(ValueError, match=r"run: the encoder TCP does not move"):
        pl.sensing.align(pl.sim.LaserTracker(r3_kinematics).measure(plant), pl.Run(dt=0.008, command=still, measured=still), r3_kinematics)


def test_too_few_samples_are_refused(r3_kinematics, plant):
    m = pl.sim.LaserTracker(r3_kinematics, rate=20.0).measure(plant)  # 59 samples in 3 s less the latency
    with pytest.raises(ValueError, match=r"measurement: 59 samples, expected at least 100 to estimate the time alignment"):
        pl.sensing.align(m, plant, r3_kinematics)
    slow = pl.sim.LaserTracker(r3_kinematics, rate=40.0).measure(plant)  # 119 samples, fewer than a fine spline needs
    with pytest.raises(ValueError, match=r"measurement: 119 samples fall inside the run \(controller times 0 to 2.992 s\), expected at least 132 to estimate"):
        pl.sensing.align(slow, plant, r3_kinematics, knot_spacing=0.05)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"search": 0.0}, ValueError, r"search: expected a finite number > 0, got 0.0"),
        ({"window": -0.008}, ValueError, r"window: expected a finite number > 0, got -0.008"),
        ({"knot_spacing": float("inf")}, ValueError, r"knot_spacing: expected a finite number > 0, got inf"),
        ({"min_samples": 1}, ValueError, r"min_samples: expected an integer >= 2, got 1"),
        ({"offset": "now"}, ValueError, r"offset: expected a real number \(s\), got 'now'"),
        ({"drift": -1.5}, ValueError, r"drift: expected a clock rate minus 1 greater than -1, got -1.5"),
        ({"window": 1e-4}, ValueError, r"measurement: no row of the run has 2 samples within its window of 0.0001 s \(min_samples, window\)"),
    ],
)
def test_bad_arguments_name_the_argument(r3_kinematics, plant, kwargs, error, match):
    m = pl.sim.LaserTracker(r3_kinematics).measure(plant)
    with pytest.raises(error, match=match):
        pl.sensing.align(m, plant, r3_kinematics, **kwargs)


def test_bad_types_are_refused(r3_kinematics, plant):
    m = pl.sim.LaserTracker(r3_kinematics).measure(plant)
    with pytest.raises(TypeError, match="measurement: expected a pathlearn.TcpMeasurement, got tuple"):
        pl.sensing.align((m.time, m.position), plant, r3_kinematics)
    with pytest.raises(TypeError, match="run: expected a pathlearn.Run, got ndarray"):
        pl.sensing.align(m, np.asarray(plant.measured), r3_kinematics)
    with pytest.raises(TypeError, match=r"kinematics: expected a pathlearn.kinematics.Kinematics \(e.g. robot.kinematics\), got NoneType"):
        pl.sensing.align(m, plant, None)
    q = np.zeros((50, 3))
    with pytest.raises(pl.ShapeError, match="run: expected 6 joints like the kinematics, got 3"):
        pl.sensing.align(m, pl.Run(dt=0.008, command=q, measured=q), r3_kinematics)


def test_a_drift_no_clock_has_is_dropped_for_the_offset_alone(r3_kinematics, plant):
    # a clock 5000 ppm fast (no real clock is: 1-200 ppm) is what a fit that trades drift for
    # offset finds on a short run of one move; it is dropped and the offset fitted alone
    m = pl.sim.LaserTracker(r3_kinematics, noise_std=0.0, clock_offset=2.0, clock_drift=5e-3).measure(plant)
    a = pl.sensing.align(m, plant, r3_kinematics)
    assert a.drift == 0.0
    b = pl.sensing.align(m, plant, r3_kinematics, drift=0.0)
    assert a.offset == b.offset
    np.testing.assert_array_equal(a.position, b.position)
    # within the bound the drift is fitted
    m = pl.sim.LaserTracker(r3_kinematics, noise_std=0.0, clock_offset=2.0, clock_drift=1.5e-3).measure(plant)
    assert abs(pl.sensing.align(m, plant, r3_kinematics).drift - 1.5e-3) < 1e-5
