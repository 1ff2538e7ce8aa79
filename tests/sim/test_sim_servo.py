"""Pieces of the servo kernel against hand-computed references, and the compiled kernel against its Python source."""

from functools import partial

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.integrate import quad

import pathlearn as pl
from pathlearn.sim import ManutecR3
from pathlearn.sim._kernel import _friction_impulse, bias_forces, equilibrium, servo_into, simulate, speed_loop
from pathlearn.sim.manutec_r3 import _current_loop_step


@pytest.mark.parametrize(("w", "D"), [(4590.0, 0.6), (7400.0, 0.27)])
def test_current_loop_update_is_the_exact_step_response(w, D):
    h = 1e-3
    S = _current_loop_step(w, D, h)
    wd = w * np.sqrt(1 - D**2)

    def step(t):  # unit step response of w²/(s² + 2 D w s + w²)
        return 1 - np.exp(-D * w * t) * (np.cos(wd * t) + D / np.sqrt(1 - D**2) * np.sin(wd * t))

    state = np.zeros(2)
    for n in range(3):
        mean = S[2] @ [*state, 1.0]
        state = S[:2] @ [*state, 1.0]
        assert state[0] == pytest.approx(step((n + 1) * h), abs=1e-12)
        assert mean == pytest.approx(quad(step, n * h, (n + 1) * h, epsabs=1e-14)[0] / h, abs=1e-10)
    # the update is exact for any period: w h = 7.4 here, where explicit Euler would diverge
    assert np.abs(np.linalg.eigvals(S[:2, :2])).max() < 1


def test_friction_sticks_when_it_can_stop_the_axis_within_the_period():
    h, rv0, peak, inv = 1e-3, 2.0, 1.5, 10.0  # friction stops up to inv * h * peak * rv0 = 0.03 rad/s
    assert _friction_impulse(0.02, inv, h, rv0, peak) == pytest.approx(-0.002)  # stuck: speed -> 0
    assert _friction_impulse(-0.03, inv, h, rv0, peak) == pytest.approx(0.003)
    assert _friction_impulse(0.05, inv, h, rv0, peak) == pytest.approx(-h * rv0)  # sliding, Coulomb level
    assert _friction_impulse(-0.05, inv, h, rv0, peak) == pytest.approx(h * rv0)


def _contact_at_home():
    tcp = pl.kinematics.manutec_r3_kinematics().position(ManutecR3().home)
    # the home TCP 6 mm inside a disc of radius 0.125 m: contact from the start
    contour = pl.contact.Contour.irregular(tcp + [0.0, 0.119, 0.0], radius=0.125)
    return pl.contact.ContourContact(contour, friction=0.2)


@pytest.mark.parametrize("with_contact", [False, True])
def test_compiled_kernel_equals_its_python_source(with_contact):
    robot = ManutecR3(noise=2e-5, seed=1, contact=_contact_at_home() if with_contact else None)
    n = 4
    t = np.arange(n) * robot.dt
    u = robot.home + 0.01 * np.outer(t**2, [1, -1, 1, -1, 1, -1])
    noise = np.random.default_rng(0).standard_normal(u.shape) * 2e-5
    model = (robot._chain, robot._drives, robot._servo, robot._contact)
    start = equilibrium(*model, u[0])
    np.testing.assert_allclose(start[0], equilibrium.py_func(*model, u[0])[0], rtol=0, atol=1e-15)
    compiled = simulate(*model, u, noise, *start)
    python = simulate.py_func(*model, u, noise, *start)
    for a, b in zip(compiled, python):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    assert np.abs(compiled[2]).max() > 5.0 if with_contact else not compiled[2].any()


@settings(max_examples=40, deadline=None)
@given(
    q=arrays(np.float64, 6, elements=st.floats(-1.2, 1.2)),
    payload=st.floats(0.0, 30.0),
)
def test_equilibrium_balances_gravity_with_springs_and_holding_currents(q, payload):
    robot = ManutecR3(payload=payload)
    chain, drives, servo = robot._chain, robot._drives, robot._servo
    q0, theta0, hold = equilibrium(chain, drives, servo, robot._contact, q)
    g = bias_forces(chain, q0, np.zeros(6))
    i, ne = drives.ratio, drives.stiffness.size
    spring = drives.stiffness * (theta0 - i[:ne] * q0[:ne])  # motor-side gear torque
    np.testing.assert_allclose(i[:ne] * spring, g[:ne], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(i * drives.torque_constant * hold, g, rtol=1e-12, atol=1e-12)
    # the motor encoders read the command, quantized
    np.testing.assert_allclose(theta0, np.round(i[:ne] * q[:ne] / servo.encoder_step[:ne]) * servo.encoder_step[:ne], rtol=0, atol=1e-12)
    np.testing.assert_allclose(q0[ne:], np.round(i[ne:] * q[ne:] / servo.encoder_step[ne:]) * servo.encoder_step[ne:] / i[ne:], rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    ("error", "integral", "expected_ref", "expected_integral"),
    [
        (0.4, 0.01, 0.5 * (0.4 + 0.01 / 0.05), 0.01 + 1e-3 * 0.4),  # 0.3 A: linear, integrates
        (20.0, 0.01, 7.0, 0.01),  # 10.1 A, clipped to +7 A: winding up further is refused
        (-3.0, 1.0, 7.0, 1.0 - 1e-3 * 3.0),  # 0.5 * (-3 + 20) = 8.5 A, clipped; the error leads back out: integrates
        (-20.0, -0.3, -7.0, -0.3),  # -13 A, clipped to -7 A, no further wind-up
        (1.0, -0.5, -4.5, -0.5 + 1e-3),  # 0.5 * (1 - 10) = -4.5 A: linear
    ],
)
def test_speed_loop_limits_the_current_and_does_not_wind_up(error, integral, expected_ref, expected_integral):
    i_ref, new = speed_loop(error, integral, 0.5, 0.05, 7.0, 1e-3)
    assert i_ref == pytest.approx(expected_ref, rel=1e-15)
    assert new == pytest.approx(expected_integral, rel=1e-15)


def _quantize_to(x, step):
    """``x`` rounded to whole encoder steps."""
    return step * np.floor(x / step + 0.5)


def _servo_step_python(servo, drives, reference, angle, speed, integral, current):
    """One servo period of the cascade, written out in plain Python (floats, no numba)."""
    torque, new_integral, new_current = [], [], []
    for j in range(reference.size):
        c = servo.encoder_step[j]
        quantize = partial(_quantize_to, step=c)
        error = servo.kp[j] * (quantize(drives.ratio[j] * reference[j]) - quantize(angle[j])) - speed[j]
        i_ref = servo.ks[j] * (error + integral[j] / servo.integral_time[j])
        limit = drives.current_limit[j]
        saturated = abs(i_ref) > limit
        winds_up = saturated and error * i_ref > 0
        new_integral.append(integral[j] if winds_up else integral[j] + servo.h * error)
        i_ref = float(np.clip(i_ref, -limit, limit))
        S = drives.current_step[j]
        state = np.array([current[j, 0], current[j, 1], i_ref])
        torque.append(drives.torque_constant[j] * (S[2] @ state))
        new_current.append(S[:2] @ state)
    return np.array(torque), np.array(new_integral), np.array(new_current)


def test_servo_step_saturates_the_current_without_winding_up():
    robot = ManutecR3()
    servo, drives = robot._servo, robot._drives
    reference = robot.home + np.array([0.05, -0.05, 0.0, 0.05, -0.05, 1e-4])  # a jump on five axes, a count or so on joint 6
    angle = drives.ratio * robot.home
    speed = np.array([0.0, 3.0, 0.5, -2.0, 0.0, 0.0])
    integral = np.array([0.0, 0.01, -0.02, 0.0, 0.03, 0.0])
    current = np.array([[1.0, 50.0], [-2.0, 0.0], [0.5, 0.0], [0.0, 0.0], [1.0, -10.0], [0.2, 0.0]])
    expected = _servo_step_python(servo, drives, reference, angle, speed, integral, current)
    got_integral, got_current, torque = integral.copy(), current.copy(), np.empty(6)
    servo_into(servo, drives, reference, angle, speed, got_integral, got_current, torque)
    np.testing.assert_allclose(torque, expected[0], rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(got_integral, expected[1], rtol=1e-14, atol=1e-18)
    np.testing.assert_allclose(got_current, expected[2], rtol=1e-14, atol=1e-14)
    # the jumps saturate axes 0, 1, 3, 4 (integrals held, current references at the limit);
    # axes 2 and 5 stay linear and integrate
    saturated = [0, 1, 3, 4]
    i_ref = servo.ks * (servo.kp * (drives.ratio * (reference - robot.home)) - speed + integral / servo.integral_time)
    assert np.all(np.abs(i_ref[saturated]) > 4 * drives.current_limit[saturated])
    assert np.all(np.abs(i_ref[[2, 5]]) < drives.current_limit[[2, 5]])
    np.testing.assert_array_equal(got_integral[saturated], integral[saturated])
    assert np.all(got_integral[[2, 5]] != integral[[2, 5]])


def test_every_kernel_compiled_once():
    # runs last in tests/sim: every call so far, free and in contact, at 4, 8 and 12 ms, used
    # one set of argument types per kernel (C-contiguous writable float64 arrays)
    robot = ManutecR3(dt=0.004, contact=_contact_at_home())
    robot.execute(np.tile(robot.home, (3, 1)))
    ManutecR3(dt=0.012).execute(np.asfortranarray(np.tile(robot.home, (3, 1))))
    for kernel in (simulate, equilibrium, servo_into, speed_loop):
        assert len(kernel.signatures) == 1, kernel
