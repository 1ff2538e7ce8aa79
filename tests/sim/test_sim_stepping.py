"""The simulated robot stepped one command cycle at a time: the same physics as execute, bit for bit."""

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.errors import LimitError, NonFiniteError, ShapeError
from pathlearn.sim import ManutecR3, ManutecR3Parameters
from pathlearn.sim.manutec_r3 import ManutecR3Stepper

AMPLITUDE = np.array([0.2, -0.15, 0.2, 0.3, -0.3, 0.4])  # rad


def _commands(robot, duration=0.6):
    """A quintic move from home over ``duration`` s, then a hold, one row every ``robot.dt``."""
    n = int(round((duration + 0.1) / robot.dt)) + 1
    s = np.clip(np.arange(n) * robot.dt / duration, 0.0, 1.0)
    return robot.home + (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * AMPLITUDE


def _stepped(robot, u):
    """measured, true, wrench (or None) of stepping ``u[0] .. u[N-2]`` from ``u[0]``: execute's rows."""
    stepper = robot.stepper(u[0])
    measured, true, wrench = [stepper.measured], [stepper.true], [stepper.wrench]
    for k in range(len(u) - 1):
        assert stepper.cycle == k
        y = stepper.step(u[k])
        np.testing.assert_array_equal(y, stepper.measured)
        measured.append(y)
        true.append(stepper.true)
        wrench.append(stepper.wrench)
    assert stepper.cycle == len(u) - 1 and stepper.time == pytest.approx((len(u) - 1) * robot.dt)
    return np.array(measured), np.array(true), None if wrench[0] is None else np.array(wrench)


def _contact_at_home():
    tcp = pl.kinematics.manutec_r3_kinematics().position(ManutecR3().home)
    contour = pl.contact.Contour.irregular(tcp + [0.0, 0.119, 0.0], radius=0.125)  # 6 mm inside: contact from the start
    return pl.contact.ContourContact(contour, friction=0.2)


@pytest.mark.parametrize("dt", [0.004, 0.008, 0.012])
@pytest.mark.parametrize("case", ["free", "noise", "contact"])
def test_stepping_is_execute_bit_for_bit(dt, case):
    kwargs = {"dt": dt, "seed": 7}
    if case == "noise":
        kwargs["noise"] = 3e-5
    if case == "contact":
        kwargs["contact"] = _contact_at_home()
    u = _commands(ManutecR3(dt=dt))
    run = ManutecR3(**kwargs).execute(u)
    measured, true, wrench = _stepped(ManutecR3(**kwargs), u)
    np.testing.assert_array_equal(measured, run.measured)
    np.testing.assert_array_equal(true, run.true)
    assert np.ptp(run.true, axis=0).min() > 0.1  # the arm moved
    if case == "contact":
        np.testing.assert_array_equal(wrench, run.wrench)
        assert np.abs(wrench[:, :3]).max() > 5.0
    else:
        assert wrench is None and run.wrench is None
    if case == "noise":
        assert not np.array_equal(measured, ManutecR3(dt=dt).execute(u).measured)  # the noise was there


@pytest.mark.parametrize("dead_time", [0.0, (0.0, 0.001, 0.016, 0.027, 0.033, 0.040)])
def test_stepping_is_execute_bit_for_bit_for_any_dead_time(dead_time):
    # dead times of no and of many command cycles, and not whole cycles: the window of kept
    # commands reaches back far enough and never needs a command not yet sent
    robot = ManutecR3(dead_time=dead_time)
    u = _commands(robot)
    run = robot.execute(u)
    measured, true, _ = _stepped(ManutecR3(dead_time=dead_time), u)
    np.testing.assert_array_equal(measured, run.measured)
    np.testing.assert_array_equal(true, run.true)


def test_a_command_shows_only_after_the_dead_time_and_is_never_needed_early():
    # a step sent at cycle s moves the links first dead_time after it was sent, as in execute:
    # what the stepper returns before then does not depend on the step
    p = ManutecR3Parameters().replace(speed_max=100.0, acceleration_max=1e5)
    robot = ManutecR3(p)
    s = 5
    u = np.tile(robot.home, (20, 1))
    u[s:, 0] += 0.02
    hold = ManutecR3(p).stepper(robot.home)
    jump = ManutecR3(p).stepper(robot.home)
    d = int(round(p.dead_time[0] / p.dt))
    for k in range(len(u) - 1):
        a, b = hold.step(robot.home), jump.step(u[k])
        if k + 1 <= s + d:
            np.testing.assert_array_equal(a, b)
    assert b[0] != a[0]


def test_limits_are_refused_naming_the_cycle_before_anything_is_simulated():
    robot = ManutecR3()
    u = _commands(robot)
    stepper = robot.stepper(u[0])
    for k in range(3):
        stepper.step(u[k])
    before = (stepper.measured, stepper.true, stepper.cycle)
    too_far = u[3].copy()
    too_far[2] = robot.limits.position_max[2] + 0.01
    with pytest.raises(LimitError, match=r"cycle 3\): joint 2 is .* above position_max"):
        stepper.step(too_far)
    too_fast = u[2].copy()
    too_fast[4] += 1.1 * robot.limits.speed[4] * robot.dt
    with pytest.raises(LimitError, match=r"speed from cycle 2 to cycle 3 on joint 4"):
        stepper.step(too_fast)
    jerk = u[2] + (u[2] - u[1])
    jerk[1] += 1.5 * robot.limits.acceleration[1] * robot.dt**2
    with pytest.raises(LimitError, match=r"acceleration from cycle 1 to cycle 3 on joint 1"):
        stepper.step(jerk)
    with pytest.raises(NonFiniteError, match="cycle 3.*joint 5"):
        stepper.step([*u[3, :5], np.nan])
    with pytest.raises(ShapeError):
        stepper.step(u[3, :5])
    np.testing.assert_array_equal(stepper.measured, before[0])
    np.testing.assert_array_equal(stepper.true, before[1])
    assert stepper.cycle == before[2]
    # the stepper is untouched: it goes on exactly as execute
    for k in range(3, len(u) - 1):
        stepper.step(u[k])
    np.testing.assert_array_equal(stepper.true, robot.execute(u).true[-1])


def test_the_first_command_is_checked_against_the_start_and_the_start_against_the_limits():
    robot = ManutecR3()
    stepper = robot.stepper(robot.home)
    away = robot.home.copy()
    away[0] += 1.1 * robot.limits.speed[0] * robot.dt
    with pytest.raises(LimitError, match=r"cycle 0\): the speed from the start pose q0 to cycle 0 on joint 0"):
        stepper.step(away)
    outside = robot.home.copy()
    outside[3] = robot.limits.position_min[3] - 0.1
    with pytest.raises(LimitError, match="q0: sample 0, joint 3"):
        robot.stepper(outside)
    with pytest.raises(LimitError, match="q0 needs a holding current"):
        ManutecR3(payload=500.0).stepper(robot.home)


def test_stepping_accepts_and_refuses_what_execute_does():
    # a start at full speed: execute checks no acceleration into sample 1, nor does the stepper
    robot = ManutecR3()
    u = robot.home + np.outer(np.arange(5) * robot.dt, 0.99 * robot.limits.speed)
    robot.execute(u)
    stepper = robot.stepper(u[0])
    for row in u[:-1]:
        stepper.step(row)


def test_two_steppers_are_independent():
    robot = ManutecR3(noise=2e-5, seed=3)
    u = _commands(robot)
    v = robot.home + 0.5 * (u - robot.home)
    a, b = robot.stepper(u[0]), robot.stepper(v[0])
    alone_a = _stepped(ManutecR3(noise=2e-5, seed=3), u)
    for k in range(len(u) - 1):  # interleaved
        a.step(u[k])
        b.step(v[k])
    np.testing.assert_array_equal(a.measured, alone_a[0][-1])
    np.testing.assert_array_equal(a.true, alone_a[1][-1])
    assert not np.array_equal(a.true, b.true)
    # the robot's next run has its own noise, and its physics is unchanged by the steppers
    run = robot.execute(u)
    np.testing.assert_array_equal(run.true, ManutecR3().execute(u).true)
    assert not np.array_equal(run.measured, alone_a[0])


def test_inputs_are_not_modified_and_outputs_are_copies():
    robot = ManutecR3()
    u = _commands(robot)
    frozen = u.copy()
    q0 = u[0].copy()
    stepper = robot.stepper(q0)
    y0 = stepper.measured
    y0[:] = 0.0
    assert stepper.measured.any()
    for k in range(4):
        y = stepper.step(u[k])
        y[:] = 0.0
        stepper.true[:] = 0.0
    np.testing.assert_array_equal(u, frozen)
    np.testing.assert_array_equal(q0, frozen[0])
    assert stepper.measured.any() and stepper.true.any()
    np.testing.assert_array_equal(stepper.true, robot.execute(u[:5]).true[4])


def test_stepper_type_and_repr():
    stepper = ManutecR3(dt=0.004).stepper(ManutecR3().home)
    assert isinstance(stepper, ManutecR3Stepper)
    assert repr(stepper) == "ManutecR3Stepper(cycle=0, time=0 s, dt=4 ms)"
    assert stepper.wrench is None and stepper.time == 0.0


def test_every_stepping_kernel_compiled_once():
    # runs last in this file: stepping free and in contact at 4, 8 and 12 ms used one set of
    # argument types per kernel called from Python (cycle_into and reference_into are called
    # only from compiled code, by step and simulate alike)
    from pathlearn.sim import _kernel

    robot = ManutecR3(dt=0.012, contact=_contact_at_home())
    robot.stepper(robot.home).step(robot.home)
    robot.execute(np.tile(robot.home, (3, 1)))
    for kernel in (_kernel.step, _kernel.sample_state_into, _kernel.new_state, _kernel.new_work, _kernel.equilibrium, _kernel.simulate):
        assert len(kernel.signatures) == 1, kernel
