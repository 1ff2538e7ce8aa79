"""The simulated Manutec r3 through its public interface: timing, measurement, start, lags, errors."""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import pathlearn as pl
from pathlearn.sim import ManutecR3, ManutecR3Parameters
from pathlearn.sim._kernel import bias_forces
from pathlearn.sim.manutec_r3 import numeric_model


@pytest.fixture(scope="module")
def robot():
    return ManutecR3()


def _hold(robot, n, q=None):
    return np.tile(robot.home if q is None else q, (n, 1))


def _smooth_move(robot, n, amplitude, duration=1.0):
    """Quintic point-to-point move by ``amplitude`` (6,) rad from home, then hold."""
    s = np.clip(np.arange(n) * robot.dt / duration, 0.0, 1.0)
    return robot.home + (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * np.asarray(amplitude)


def _best_delay(t, u, y):
    """Delay (s) minimising the squared difference between ``y(t)`` and ``u(t - delay)``."""
    late = t > 2.0
    result = minimize_scalar(lambda tau: np.mean((y[late] - np.interp(t[late] - tau, t, u)) ** 2), bounds=(0.0, 0.3), method="bounded", options={"xatol": 1e-6})
    return result.x


def test_is_a_position_controlled_robot(robot):
    assert isinstance(robot, pl.PositionControlledRobot)
    assert robot.n_joints == 6 and robot.dt == 0.008
    np.testing.assert_allclose(robot.resolution, 2 * np.pi / (2000 * np.abs([105, 210, 60, 99, 79.2, 99])))
    np.testing.assert_array_equal(robot.limits.speed, [3, 1.5, 5, 3.1, 3.1, 4.1])
    np.testing.assert_array_equal(robot.limits.acceleration, [15, 15, 15, 60, 60, 60])
    assert np.all(robot.limits.position_min < robot.home) and np.all(robot.home < robot.limits.position_max)
    np.testing.assert_array_equal(robot.kinematics.tool_offset, robot.tool_offset)
    np.testing.assert_array_equal(robot.kinematics.position_max, robot.limits.position_max)
    home = robot.home
    home[0] = 1.0
    assert robot.home[0] == 0.0  # a fresh copy each time


def test_overrides_reach_the_parameters():
    base = ManutecR3Parameters()
    robot = ManutecR3(base.replace(ks=0.4), payload=5.0, seed=3, dt=0.004, kp=10.0, dead_time=0.02, encoder_counts=4000, noise=1e-5, tool_offset=(0, 0, 0.1))
    p = robot.parameters
    assert (p.payload_mass, p.seed, p.ks[0]) == (5.0, 3, 0.4)
    np.testing.assert_array_equal(p.kp, 10.0)
    np.testing.assert_array_equal(p.dead_time, 0.02)
    assert robot.dt == p.dt == 0.004 and p.substeps == 4
    np.testing.assert_array_equal(p.dead_time_steps, 20)
    np.testing.assert_allclose(robot.resolution, base.resolution / 2)
    np.testing.assert_array_equal(p.noise, 1e-5)
    np.testing.assert_array_equal(robot.kinematics.tool_offset, [0, 0, 0.1])
    assert ManutecR3().parameters.payload_mass == 15.0  # defaults untouched


@pytest.mark.parametrize("dead_time", [None, (0.0, 0.008, 0.016, 0.024, 0.032, 0.040)])
def test_a_step_shows_exactly_the_configured_dead_time(dead_time):
    # limits opened so that a step can be commanded; 20 mrad moves every motor by many counts
    p = ManutecR3Parameters().replace(speed_max=100.0, acceleration_max=1e5)
    robot = ManutecR3(p, dead_time=dead_time)
    d = np.round(robot.parameters.dead_time / robot.dt).astype(int)  # whole command cycles here
    np.testing.assert_array_equal(d, [2, 3, 2, 3, 2, 3] if dead_time is None else range(6))
    s = 5
    for j in range(6):
        u = _hold(robot, 20)
        u[s:, j] += 0.02
        measured = robot.execute(u).measured[:, j]
        first = int(np.argmax(measured != measured[0]))
        assert first == s + d[j] + 1, f"joint {j}"


def test_measured_is_on_the_encoder_grid_and_true_is_not(robot):
    run = robot.execute(_smooth_move(robot, 200, [0.2, -0.15, 0.2, 0.3, -0.3, 0.4]))
    counts = run.measured / robot.resolution
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-6)
    true_counts = run.true / robot.resolution
    assert np.abs(true_counts - np.round(true_counts)).max() > 0.4
    # encoder and true angles differ by the quantization and, on axes 1-3, the gear deflection
    assert np.abs(run.measured - run.true)[:, 3:].max() <= 0.5 * robot.resolution[3:].max() + 1e-12


def test_same_seed_same_run_and_noise_stays_on_the_grid():
    u = _hold(ManutecR3(), 60)
    a = ManutecR3(seed=7, noise=1e-4).execute(u)
    b = ManutecR3(seed=7, noise=1e-4).execute(u)
    c = ManutecR3(seed=8, noise=1e-4).execute(u)
    np.testing.assert_array_equal(a.measured, b.measured)
    np.testing.assert_array_equal(a.true, b.true)
    assert np.any(a.measured != c.measured)
    counts = a.measured / ManutecR3().resolution
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-6)
    # the noise does not reach the servo: the arm itself stays put
    np.testing.assert_array_equal(a.true, c.true)


def test_starts_at_rest_in_equilibrium_without_transient(robot, rng):
    for q in (robot.home, rng.uniform(0.5 * robot.limits.position_min, 0.5 * robot.limits.position_max)):
        u = _hold(robot, 250, q)
        run = robot.execute(u)
        assert np.all(run.measured == run.measured[0])
        assert np.abs(run.measured[0] - q).max() <= 0.5 * robot.resolution.max()
        assert np.ptp(run.true, axis=0).max() < 1e-12
        # links 1-3 hang on their gear springs; 4-6 are rigid
        p = robot.parameters
        g = bias_forces(numeric_model(p)[0], run.true[0], np.zeros(6))
        deflection = -g[:3] / (p.gear_ratio[:3] ** 2 * p.gear_stiffness)
        np.testing.assert_allclose(run.true[0, :3] - run.measured[0, :3], deflection, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(run.true[0, 3:], run.measured[0, 3:], rtol=0, atol=1e-15)
    assert np.abs(deflection).max() > 1e-4  # a visible sag on axes 2 and 3


def test_rigid_axes_stick_after_a_move_without_chatter(robot):
    run = robot.execute(_smooth_move(robot, 400, [0.2] * 6))
    late = run.true[250:]  # from 1 s after the end of the move
    assert np.all(late[:, 3:] == late[0, 3:])
    assert np.all(run.measured[250:] == run.measured[250])


def test_lags_are_those_of_the_paper_and_differ_between_joints(robot):
    t = np.arange(750) * robot.dt
    u = robot.home + 0.15 * np.sin(2 * np.pi * 0.4 * t)[:, None] * np.ones(6)
    run = robot.execute(u)
    lags = np.array([_best_delay(t, u[:, j], run.measured[:, j]) for j in range(6)])
    assert np.all((0.05 < lags) & (lags < 0.1)), lags
    assert np.ptp(lags) > 0.015, lags


def test_execute_leaves_its_input_alone_and_returns_read_only_fresh_arrays(robot):
    u = _smooth_move(robot, 50, [0.05] * 6)
    before = u.copy()
    run = robot.execute(u)
    np.testing.assert_array_equal(u, before)
    assert u.flags.writeable
    assert not run.measured.flags.writeable and not run.true.flags.writeable
    assert not np.shares_memory(run.command, u)


def _ramp(robot, n, start, slope):
    """Hold, then every joint ramps by ``slope`` rad per sample from sample ``start`` on."""
    return robot.home + np.outer(np.maximum(np.arange(n) - start + 1, 0) * slope, np.ones(6))


def _bad(robot, k, j, value):
    u = _hold(robot, 10)
    u[k, j] = value
    return u


@pytest.mark.parametrize(
    ("make", "error", "match"),
    [
        (lambda r: _bad(r, 3, 2, np.nan), pl.NonFiniteError, r"commands: sample 3, joint 2 is nan"),
        (lambda r: _bad(r, 4, 1, np.inf), pl.NonFiniteError, r"sample 4, joint 1 is inf"),
        (lambda r: _hold(r, 10)[:, :5], pl.ShapeError, r"commands: expected 6 joints"),
        (lambda r: _hold(r, 1)[0], pl.ShapeError, r"commands: expected a 2-D array"),
        (lambda r: np.full((5, 6), 3.0), pl.LimitError, r"commands: sample 0, joint 0 is 3 rad, above position_max"),
        (lambda r: _bad(r, 9, 1, r.home[1] + 0.05), pl.LimitError, r"speed from sample 8 to 9 on joint 1 .* above the limit 1.5"),
        (lambda r: _ramp(r, 10, start=5, slope=1.2e-3), pl.LimitError, r"acceleration from sample 3 to 5 on joint 0 is 18.75 rad/s²"),
    ],
)
def test_bad_commands_raise_clear_errors(robot, make, error, match):
    with pytest.raises(error, match=match):
        robot.execute(make(robot))


def test_a_load_the_motors_cannot_hold_is_refused():
    robot = ManutecR3(payload=400.0)
    with pytest.raises(pl.LimitError, match=r"sample 0 needs a holding current of .* A on joint 1, above its limit 7.7\d* A"):
        robot.execute(_hold(robot, 5))


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"kp": -1.0}, ValueError, r"kp: expected values > 0"),
        ({"dead_time": 0.0165}, ValueError, r"dead_time\[0\]: expected a whole multiple of the servo period 0.001 s, got 0.0165 s"),
        ({"dead_time": -0.001}, ValueError, r"dead_time: expected values >= 0"),
        ({"dead_time": (0.01, 0.02)}, pl.ShapeError, r"dead_time: expected shape \(6,\), got \(2,\)"),
        ({"dt": 0.0045}, ValueError, r"dt: expected a positive whole multiple of the servo period 0.001 s, got 0.0045 s"),
        ({"dt": 0.0004}, ValueError, r"dt: expected a positive whole multiple of the servo period 0.001 s, got 0.0004 s"),
        ({"encoder_counts": 0}, ValueError, r"encoder_counts\[0\]: expected an integer >= 1"),
        ({"noise": np.nan}, pl.NonFiniteError, r"noise: element 0 is nan"),
        ({"payload": -1.0}, ValueError, r"payload_mass: expected a finite number >= 0"),
        ({"seed": -1}, ValueError, r"seed: expected an integer >= 0"),
        ({"tool_offset": (0.0, 0.1)}, pl.ShapeError, r"tool_offset: expected 3 values"),
    ],
)
def test_bad_overrides_raise_clear_errors(kwargs, error, match):
    with pytest.raises(error, match=match):
        ManutecR3(**kwargs)


@pytest.mark.parametrize(
    ("changes", "error", "match"),
    [
        ({"joint_offsets": np.zeros((5, 3))}, pl.ShapeError, r"joint_offsets: expected shape \(6, 3\), got \(5, 3\)"),
        ({"joint_axes": np.ones((6, 3))}, ValueError, r"joint_axes: expected unit vectors"),
        (
            {"joint_offsets": np.vstack([ManutecR3Parameters().joint_offsets[:5], [0.02, 0.0, 0.125]])},
            ValueError,
            r"not the r3's spherical-wrist layout .* got a5 = -0.02",
        ),
        ({"link_inertias": -np.ones((6, 3, 3))}, ValueError, r"link_inertias: expected symmetric positive definite"),
        ({"stiction_peak": 0.5}, ValueError, r"stiction_peak: expected stiction peak factors >= 1"),
        ({"gear_ratio": (1, 2, 3, 4, 5, 0)}, ValueError, r"gear_ratio: expected non-zero values"),
        ({"gear_stiffness": (1.0, 2.0)}, pl.ShapeError, r"gear_stiffness: expected shape \(3,\), got \(2,\)"),
        ({"dt": 0.0}, ValueError, r"dt: expected a finite number > 0"),
        ({"servo_period": 0.0}, ValueError, r"servo_period: expected a finite number > 0"),
        ({"servo_period": 0.003}, ValueError, r"dt: expected a positive whole multiple of the servo period 0.003 s, got 0.008 s"),
    ],
)
def test_bad_parameters_raise_clear_errors(changes, error, match):
    with pytest.raises(error, match=match):
        ManutecR3Parameters().replace(**changes)


def test_parameters_are_read_only_and_must_be_given_as_parameters():
    p = ManutecR3Parameters()
    with pytest.raises(ValueError, match="read-only"):
        p.kp[0] = 1.0
    with pytest.raises(TypeError, match="parameters: expected a ManutecR3Parameters, got dict"):
        ManutecR3({"kp": 1.0})
