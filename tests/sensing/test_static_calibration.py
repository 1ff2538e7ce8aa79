"""Static calibration with an external sensor: the calibration motion, the deflection at its rests
(hand-made exact cases on a linear plant with a known deflection; the sensor's noise; the errors),
and on the simulated r3 against the deflection the simulator's gears really have."""

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.sensing import StaticDeflection, calibration_motion, calibration_poses, static_deflection

HOME = pl.kinematics.MANUTEC_R3_HOME
R3_LIMITS = pl.sim.ManutecR3().limits


def plant():
    """A 6-joint linear plant with the r3's limits and home (it settles exactly: static gain 1)."""
    plant = pl.sim.LinearPlant(np.tile([0.2, 0.5, 0.3], (6, 1)), n_t=2, limits=R3_LIMITS)
    plant.home = HOME
    return plant


def deflection_of(q):
    """A known pose-dependent joint deflection (rad): ~1 mrad on joints 2-3, as gravity bends the r3."""
    q = np.atleast_2d(q)
    return np.column_stack(
        [np.zeros(len(q)), 1e-3 * np.cos(q[:, 1]), 6e-4 * np.cos(q[:, 1] + q[:, 2]), np.zeros(len(q)), 1e-4 * np.sin(q[:, 4]), np.zeros(len(q))]
    )


def bent(run):
    """``run`` with the links short of the encoders by :func:`deflection_of` their pose."""
    q = np.asarray(run.measured)
    return pl.Run(dt=run.dt, command=run.command, measured=q, true=q - deflection_of(q))


@pytest.fixture(scope="module")
def calibration_run():
    robot = plant()
    poses = calibration_poses(robot, 12, seed=3)
    return poses, bent(robot.execute(calibration_motion(robot, poses)))


def test_calibration_poses_stay_inside_the_limits_around_home():
    poses = calibration_poses(plant(), 500, spread=0.5, seed=1)
    half = 0.5 * (R3_LIMITS.position_max - R3_LIMITS.position_min)
    assert poses.shape == (500, 6)
    assert np.all(np.abs(poses - HOME) <= 0.5 * half + 1e-12)
    assert np.all(poses >= R3_LIMITS.position_min + 0.1 * half - 1e-12) and np.all(poses <= R3_LIMITS.position_max - 0.1 * half + 1e-12)
    np.testing.assert_array_equal(poses, calibration_poses(plant(), 500, spread=0.5, seed=1))
    assert np.ptp(poses, axis=0).min() > 0.5 * half.min()  # spread, not clustered


def test_calibration_motion_rests_at_every_pose_within_a_share_of_the_limits():
    robot = plant()
    poses = calibration_poses(robot, 6, seed=2)
    poses[3] = poses[2]  # a repeated pose: just a longer rest
    u = calibration_motion(robot, poses, dwell=0.4, speed_fraction=0.5)
    q = np.asarray(u)
    assert u.dt == robot.dt
    np.testing.assert_array_equal(q[0], poses[0])
    np.testing.assert_array_equal(q[-1], poses[-1])
    for p in poses:  # each pose held for the dwell (50 rows) somewhere
        held = np.all(q == p, axis=1)
        assert np.convolve(held, np.ones(50), "valid").max() == 50
    v = np.diff(q, axis=0) / robot.dt
    a = np.diff(q, 2, axis=0) / robot.dt**2
    assert np.all(np.abs(v) <= 0.5 * R3_LIMITS.speed * (1 + 1e-6))
    assert np.all(np.abs(a) <= 0.5 * R3_LIMITS.acceleration * (1 + 1e-9))
    R3_LIMITS.check(q, robot.dt, from_rest=True)


def test_noise_free_deflection_is_found_exactly_at_each_rest(r3_kinematics, calibration_run):
    poses, run = calibration_run
    tracker = pl.sim.LaserTracker(r3_kinematics, noise_std=0.0, latency=0.004, clock_offset=12.3, clock_drift=150e-6)
    m = tracker.measure(run)
    position = m.position.copy()
    found = static_deflection(m, run, r3_kinematics, settle=0.3)
    np.testing.assert_array_equal(m.position, position)  # not modified
    assert found.n_rests == len(poses)
    np.testing.assert_allclose(found.pose, poses, atol=1e-12)  # the plant settles on its command
    expected = r3_kinematics.position(poses) - r3_kinematics.position(poses - deflection_of(poses))
    assert np.abs(expected).max() > 5e-4  # about a millimetre at the TCP
    np.testing.assert_allclose(found.offset, expected, rtol=0, atol=5e-8)  # 50 nm: the resampling
    # each rest averaged the rows from 0.3 s after the command stopped to the end of the dwell (0.6 s)
    assert np.all(np.abs(found.n_samples - 0.3 / run.dt) <= 2)
    assert not found.pose.flags.writeable and not found.offset.flags.writeable


def test_the_sensor_noise_averages_down_over_each_rest(r3_kinematics, calibration_run):
    poses, run = calibration_run
    expected = r3_kinematics.position(poses) - r3_kinematics.position(poses - deflection_of(poses))
    errors = []
    for seed in range(4):
        m = pl.sim.LaserTracker(r3_kinematics, noise_std=15e-6, seed=seed).measure(run)
        errors.append(static_deflection(m, run, r3_kinematics).offset - expected)
    rms = float(np.sqrt(np.mean(np.square(errors))))
    # 15 um per sample at 1 kHz over 0.3 s of rest: about 15 / sqrt(300) = 0.9 um, give or take the resampling
    assert 0.2e-6 < rms < 3e-6


def test_dropouts_shorten_the_rests_and_a_rest_the_sensor_lost_is_left_out(r3_kinematics, calibration_run):
    poses, run = calibration_run
    m = pl.sim.LaserTracker(r3_kinematics, noise_std=0.0).measure(run)
    t_rest = np.flatnonzero(np.all(np.asarray(run.command) == poses[5], axis=1))[[0, -1]] * run.dt
    lost = (m.time >= t_rest[0] - 0.1) & (m.time <= t_rest[1] + 0.1)
    blind = pl.TcpMeasurement(m.time[~lost], m.position[~lost])
    found = static_deflection(blind, run, r3_kinematics)
    assert found.n_rests == len(poses) - 1 and found.unseen == 1
    np.testing.assert_allclose(found.pose, np.delete(poses, 5, axis=0), atol=1e-12)
    # a sensor that saw the moves but none of the rests long enough
    at_rest = np.zeros(m.time.size, dtype=bool)
    for p in poses:
        rows = np.flatnonzero(np.all(np.asarray(run.command) == p, axis=1))
        at_rest |= (m.time >= rows[0] * run.dt + 0.25) & (m.time <= rows[-1] * run.dt + 0.01)
    with pytest.raises(ValueError, match=r"measurement: saw none of the run's 12 rests for 20 rows from 0.3 s after its command stopped"):
        static_deflection(pl.TcpMeasurement(m.time[~at_rest], m.position[~at_rest]), run, r3_kinematics)


def test_bad_inputs_name_the_argument(r3_kinematics, calibration_run):
    robot = plant()
    poses, run = calibration_run
    outside = poses.copy()
    outside[2, 1] = 3.0
    with pytest.raises(pl.LimitError, match=r"poses: pose 2 puts joint 1 at 3 rad"):
        calibration_motion(robot, outside)
    with pytest.raises(ValueError, match="dwell"):
        calibration_motion(robot, poses, dwell=0.0)
    with pytest.raises(ValueError, match="speed_fraction: expected a share of the limits in \\(0, 1\\], got 1.5"):
        calibration_motion(robot, poses, speed_fraction=1.5)
    with pytest.raises(pl.ShapeError, match="poses"):
        calibration_motion(robot, poses[:, :5])
    with pytest.raises(ValueError, match="spread"):
        calibration_poses(robot, 5, spread=2.0)
    m = pl.sim.LaserTracker(r3_kinematics, noise_std=0.0).measure(run)
    with pytest.raises(TypeError, match="run: expected a pathlearn.Run"):
        static_deflection(m, np.asarray(run.measured), r3_kinematics)
    with pytest.raises(ValueError, match="run: no rest with 20 valid sensed rows 5 s after"):
        static_deflection(m, run, r3_kinematics, settle=5.0)
    with pytest.raises(pl.ShapeError, match="offset, n_samples"):
        StaticDeflection(np.zeros((3, 6)), np.zeros((2, 3)), np.ones(3))


def test_on_the_r3_the_calibration_gives_the_gears_own_deflection_at_other_poses(r3_kinematics):
    """The static term fitted to a path at rest at home and a calibration, against the deflection
    the simulator's gears show at poses neither visited (encoders minus links)."""
    robot = pl.sim.ManutecR3(seed=0)
    kin = robot.kinematics
    run = robot.execute(calibration_motion(robot, calibration_poses(robot, 40, seed=0)))
    found = static_deflection(pl.sim.LaserTracker(kin, seed=0).measure(run), run, kin)
    model = pl.identification.JointModels(dt=0.016, command_dt=0.008, n_t=(1,) * 6, g=(np.array([1.0]),) * 6, g0=np.zeros(6), noise_std=np.zeros(6))

    def bent_by(q):
        rest = robot.execute(np.tile(q, (150, 1)))
        return np.asarray(rest.measured)[-1] - np.asarray(rest.true)[-1]

    w = np.tile(robot.home, (50, 1))  # the path: at rest at home, commanded its deflection ahead
    ff = pl.Feedforward(n_w=2, static="gravity").fit(w, w + bent_by(robot.home), model=model, kinematics=kin, deflection=found)
    for q in calibration_poses(robot, 5, seed=99):
        truth = bent_by(q)
        term = np.asarray(ff.apply(np.tile(q, (2, 1))))[0] - q
        assert np.abs(truth[1:3]).max() > 2e-4  # the arm joints bend by tenths of a mrad or more
        # a position-only sensor splits the deflection between joints 2 and 3 less well than it sees
        # the TCP: joints 2-3 to 25 % or 30 urad, the TCP within 40 um of where it should be (the
        # deflection alone moves it by about a millimetre)
        np.testing.assert_allclose(term[1:3], truth[1:3], rtol=0.25, atol=3e-5)
        assert np.linalg.norm(kin.position(q - truth) - kin.position(q)) > 3e-4
        assert np.linalg.norm(kin.position(q + term - truth) - kin.position(q)) < 40e-6


@pytest.mark.parametrize("step", [1e-6, 1e-4, 3e-3, 0.05, 1.0])
def test_moves_of_any_size_keep_the_sampled_speed_and_acceleration_within_the_share(step):
    # a move of a few samples overshoots the cycloid's peak when sampled: it must be slowed
    robot = plant()
    poses = np.array([HOME, HOME + step * np.array([1.0, -0.5, 0.3, 1.0, 0.2, -1.0]), HOME])
    q = np.asarray(calibration_motion(robot, poses, dwell=0.1, speed_fraction=0.8))
    assert np.all(np.abs(np.diff(q, axis=0)) / robot.dt <= 0.8 * R3_LIMITS.speed * (1 + 1e-9))
    assert np.all(np.abs(np.diff(q, 2, axis=0)) / robot.dt**2 <= 0.8 * R3_LIMITS.acceleration * (1 + 1e-9))


def test_without_a_home_the_poses_centre_on_the_middle_of_the_limits():
    limits = pl.JointLimits(position_min=[-1.0, 0.0, 2.0], position_max=[1.0, 2.0, 3.0], speed=[1.0] * 3, acceleration=[5.0] * 3)
    robot = pl.sim.LinearPlant(np.tile([0.5, 0.5], (3, 1)), limits=limits)
    poses = calibration_poses(robot, 2000, spread=0.8, seed=0)
    np.testing.assert_allclose(poses.mean(axis=0), [0.0, 1.0, 2.5], atol=0.03)
    assert np.all(np.abs(poses - [0.0, 1.0, 2.5]) <= 0.8 * np.array([1.0, 1.0, 0.5]) + 1e-12)


@pytest.mark.parametrize("dt", [0.004, 0.012])
def test_other_command_periods_settle_and_average_in_seconds(r3_kinematics, dt):
    robot = pl.sim.LinearPlant(np.tile([0.2, 0.5, 0.3], (6, 1)), n_t=2, dt=dt, limits=R3_LIMITS)
    poses = calibration_poses(robot, 5, seed=1)
    run = bent(robot.execute(calibration_motion(robot, poses, dwell=0.8)))
    found = static_deflection(pl.sim.LaserTracker(r3_kinematics, noise_std=0.0).measure(run), run, r3_kinematics, settle=0.4, window=3 * dt)
    assert found.n_rests == 5
    assert np.all(np.abs(found.n_samples * dt - 0.4) <= 2 * dt)  # rows from 0.4 s after the stop to the end of the 0.8 s rest
    expected = r3_kinematics.position(poses) - r3_kinematics.position(poses - deflection_of(poses))
    np.testing.assert_allclose(found.offset, expected, rtol=0, atol=2e-7)  # 0.2 um of a millimetre: the resampling
