"""The simulated laser tracker: its clock, latency, noise, dropouts, orientation, and the true TCP
between the rows checked against the simulator's own finer motion."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import pathlearn as pl
from pathlearn.reports import experiments
from pathlearn.sim.tracker import dropouts

DT = 0.008


def linear_run(kinematics, seconds=2.0, dt=DT):
    """A 6-joint run whose true joint angles move linearly in time (a cubic spline reproduces them
    exactly): true = measured = command = home + rate * t."""
    t = np.arange(int(round(seconds / dt)) + 1)[:, None] * dt
    rate = np.array([0.05, -0.04, 0.03, 0.1, -0.08, 0.12])  # rad/s
    q = pl.kinematics.MANUTEC_R3_HOME + rate * t
    return pl.Run(dt=dt, command=q, measured=q, true=q), rate


def exact(kinematics, t, rate):
    """The true TCP of :func:`linear_run` at controller times ``t`` (s): position and rotation."""
    return kinematics.forward(pl.kinematics.MANUTEC_R3_HOME + rate * np.asarray(t)[:, None])


def test_a_tracker_is_a_tcp_sensor(r3_kinematics):
    tracker = pl.sim.LaserTracker(r3_kinematics)
    assert isinstance(tracker, pl.TcpSensor)
    assert "1000 Hz" in repr(tracker)


def test_samples_are_regular_in_the_trackers_clock_and_cover_latency_to_the_last_row(r3_kinematics):
    run, rate = linear_run(r3_kinematics)
    offset, drift, latency, hz = 12.3456789, 200e-6, 0.005, 1000.0
    tracker = pl.sim.LaserTracker(r3_kinematics, rate=hz, latency=latency, noise_std=0.0, clock_offset=offset, clock_drift=drift)
    m = tracker.measure(run)
    ticks = m.time * hz
    np.testing.assert_allclose(ticks, np.round(ticks), atol=1e-6)  # its own ticks j / rate
    np.testing.assert_allclose(np.diff(m.time), 1 / hz, rtol=1e-6)
    end = (run.n_samples - 1) * DT
    first, last = offset + (1 + drift) * latency, offset + (1 + drift) * end  # tau at t = latency and t = T
    assert first <= m.time[0] < first + 1 / hz
    assert last - 1 / hz < m.time[-1] <= last
    # each sample is the true TCP at its controller time t = (tau - offset) / (1 + drift)
    t = (m.time - offset) / (1 + drift)
    np.testing.assert_allclose(tracker.controller_time(m.time), t)
    np.testing.assert_allclose(tracker.tracker_time(t), m.time)
    np.testing.assert_allclose(m.position, exact(r3_kinematics, t, rate)[0], atol=1e-12)
    assert m.orientation is None


def test_the_noise_has_the_given_deviation_and_a_distance_dependent_part(r3_kinematics):
    run, _ = linear_run(r3_kinematics, seconds=20.0)
    clean = pl.sim.LaserTracker(r3_kinematics, noise_std=0.0).measure(run).position
    noisy = pl.sim.LaserTracker(r3_kinematics, noise_std=15e-6, seed=3).measure(run).position
    error = noisy - clean
    assert error.shape[0] > 19_000
    np.testing.assert_allclose(error.std(axis=0), 15e-6, rtol=0.03)
    np.testing.assert_allclose(error.mean(axis=0), 0.0, atol=4 * 15e-6 / np.sqrt(error.shape[0]))
    station = np.array([2.5, 0.0, 0.5])
    far = pl.sim.LaserTracker(r3_kinematics, noise_std=10e-6, noise_per_metre=5e-6, station=station, seed=3).measure(run).position
    distance = np.linalg.norm(clean - station, axis=1)
    expected = 10e-6 + 5e-6 * distance
    np.testing.assert_allclose(((far - clean) / expected[:, None]).std(), 1.0, rtol=0.03)


def test_successive_measurements_draw_fresh_noise_and_trackers_built_alike_agree(r3_kinematics):
    run, _ = linear_run(r3_kinematics)
    a, b = pl.sim.LaserTracker(r3_kinematics, seed=5), pl.sim.LaserTracker(r3_kinematics, seed=5)
    first = a.measure(run)
    np.testing.assert_array_equal(first.position, b.measure(run).position)
    assert not np.array_equal(first.position, a.measure(run).position)


def test_dropouts_remove_rows_in_bursts_and_leave_the_noise_of_the_others(r3_kinematics):
    run, _ = linear_run(r3_kinematics, seconds=60.0)
    full = pl.sim.LaserTracker(r3_kinematics, seed=2).measure(run)
    lossy = pl.sim.LaserTracker(r3_kinematics, seed=2, dropout=0.05, dropout_burst=0.02).measure(run)
    assert np.isfinite(lossy.position).all()  # missing rows, never NaN
    kept = np.isin(full.time, lossy.time)
    assert kept.sum() == lossy.n_samples
    np.testing.assert_array_equal(full.position[kept], lossy.position)  # the noise does not depend on dropout
    lost = ~kept
    assert 0.035 < lost.mean() < 0.065  # about 150 bursts of 20 samples
    starts = np.flatnonzero(lost[1:] & ~lost[:-1]).size + int(lost[0])
    assert 10 < lost.sum() / starts < 30  # mean burst length 20 samples (0.02 s at 1 kHz)


def test_the_dropout_chain_has_the_stationary_fraction_and_burst_length():
    lost = dropouts(np.random.default_rng(0), 2_000_000, 0.01, 50.0)
    assert lost.mean() == pytest.approx(0.01, rel=0.15)
    bursts = np.flatnonzero(lost[1:] & ~lost[:-1]).size
    assert lost.sum() / bursts == pytest.approx(50.0, rel=0.1)
    assert not dropouts(np.random.default_rng(0), 100, 0.0, 50.0).any()


def test_orientation_as_a_six_dof_probe(r3_kinematics):
    run, rate = linear_run(r3_kinematics, seconds=10.0)
    exact_probe = pl.sim.LaserTracker(r3_kinematics, noise_std=0.0, orientation=True, orientation_noise_std=0.0, clock_offset=0.7)
    m = exact_probe.measure(run)
    _, R = exact(r3_kinematics, exact_probe.controller_time(m.time), rate)
    np.testing.assert_allclose(Rotation.from_quat(m.orientation, scalar_first=True).as_matrix(), R, atol=1e-12)
    assert m.orientation[0, 0] >= 0 and (np.einsum("ij,ij->i", m.orientation[1:], m.orientation[:-1]) > 0).all()
    noisy = pl.sim.LaserTracker(r3_kinematics, orientation=True, orientation_noise_std=1e-4, seed=1).measure(run)
    turn = Rotation.from_quat(noisy.orientation, scalar_first=True) * Rotation.from_quat(m.orientation, scalar_first=True).inv()
    np.testing.assert_allclose(turn.as_rotvec().std(axis=0), 1e-4, rtol=0.05)


def test_the_true_tcp_between_rows_matches_the_simulators_motion_at_1_ms():
    # The 8 ms run simulated again at a 1 ms command period, the commands linearly interpolated
    # and delayed by 7 ms: the servo reference (the commands interpolated at t - dead_time - dt)
    # is then the same at every servo step, and so is the motion: its rows agree bit for bit.
    robot = pl.sim.ManutecR3()
    _, q = experiments.joint_path(robot, experiments.TABLE1_PATH, 375)
    run = robot.execute(q)
    t8 = run.time
    t1 = np.arange(8 * (run.n_samples - 1) + 1) * 0.001
    u1 = np.column_stack([np.interp(t1 - 0.007, t8, np.asarray(q)[:, j]) for j in range(6)])
    fine = pl.sim.ManutecR3(robot.parameters.replace(dt=0.001, acceleration_max=1e6, speed_max=100.0)).execute(u1)
    np.testing.assert_array_equal(fine.true[::8], run.true)
    tracker = pl.sim.LaserTracker(robot.kinematics, latency=0.0, noise_std=0.0)
    m = tracker.measure(run)
    np.testing.assert_allclose(m.time, t1, atol=1e-12)
    error = np.linalg.norm(m.position - robot.kinematics.position(fine.true), axis=1)
    # cubic spline in joint space: 0.11 um rms, 1.13 um at most (linear: 4.1 um rms, 14 um)
    assert np.sqrt(np.mean(error**2)) < 0.2e-6
    assert error.max() < 2e-6


def test_a_run_without_true_motion_is_refused(r3_kinematics):
    run, _ = linear_run(r3_kinematics)
    real = pl.Run(dt=run.dt, command=run.command, measured=run.measured)
    with pytest.raises(ValueError, match=r"run.true: is None \(a real robot's run"):
        pl.sim.LaserTracker(r3_kinematics).measure(real)


def test_measure_refuses_other_runs(r3_kinematics):
    tracker = pl.sim.LaserTracker(r3_kinematics, latency=0.5)
    with pytest.raises(TypeError, match="run: expected a pathlearn.Run, got ndarray"):
        tracker.measure(np.zeros((10, 6)))
    q = np.zeros((10, 3))
    with pytest.raises(pl.ShapeError, match="run: expected 6 joints like the kinematics, got 3"):
        tracker.measure(pl.Run(dt=DT, command=q, measured=q, true=q))
    run, _ = linear_run(r3_kinematics, seconds=0.4)
    with pytest.raises(ValueError, match=r"run: lasts 0.4 s \(its last row\), no longer than the tracker's latency 0.5 s"):
        tracker.measure(run)


def test_measure_leaves_the_run_unchanged(r3_kinematics):
    run, _ = linear_run(r3_kinematics)
    before = {name: np.array(getattr(run, name)) for name in ("command", "measured", "true")}
    pl.sim.LaserTracker(r3_kinematics, dropout=0.1, orientation=True).measure(run)
    for name, value in before.items():
        np.testing.assert_array_equal(getattr(run, name), value)


@pytest.mark.parametrize(
    ("argument", "value", "match"),
    [
        ("rate", 0.0, r"rate: expected a finite number > 0, got 0.0"),
        ("latency", -0.001, r"latency: expected a finite number >= 0, got -0.001"),
        ("noise_std", float("nan"), r"noise_std: expected a finite number >= 0, got nan"),
        ("seed", -1, r"seed: expected a seed, an integer >= 0, got -1"),
        ("clock_offset", "0.3", r"clock_offset: expected a real number \(s\), got '0.3'"),
        ("clock_drift", -1.0, r"clock_drift: expected a clock rate minus 1 greater than -1 .* got -1.0"),
        ("clock_drift", float("inf"), r"clock_drift: expected a finite number"),
        ("noise_per_metre", -1e-6, r"noise_per_metre: expected a finite number >= 0"),
        ("station", (1.0, 2.0), r"station: expected 3 values, got 2"),
        ("dropout", 1.0, r"dropout: expected a fraction of lost samples in \[0, 1\), got 1.0"),
        ("dropout_burst", 0.0, r"dropout_burst: expected a finite number > 0, got 0.0"),
        ("orientation_noise_std", -1.0, r"orientation_noise_std: expected a finite number >= 0"),
    ],
)
def test_bad_arguments_name_the_argument(r3_kinematics, argument, value, match):
    with pytest.raises(ValueError, match=match):
        pl.sim.LaserTracker(r3_kinematics, **{argument: value})


def test_bad_types_are_refused(r3_kinematics):
    with pytest.raises(TypeError, match=r"kinematics: expected a pathlearn.kinematics.Kinematics \(e.g. robot.kinematics\), got str"):
        pl.sim.LaserTracker("r3")
    with pytest.raises(TypeError, match=r"orientation: expected True or False, got 1 \(int\)"):
        pl.sim.LaserTracker(r3_kinematics, orientation=1)
