"""The simulated robot at command periods of 4, 8 and 12 ms: the same physics in physical time."""

import numpy as np
import pytest

from pathlearn.sim import ManutecR3, ManutecR3Parameters

PERIODS = (0.004, 0.008, 0.012)
AMPLITUDE = np.array([0.2, -0.15, 0.2, 0.3, -0.3, 0.4])  # rad
DURATION = 1.5  # s, of the quintic move


def _quintic(t):
    s = np.clip((t - 0.096) / DURATION, 0.0, 1.0)
    return (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * AMPLITUDE


def test_a_smooth_motion_gives_the_same_link_motion_at_every_period():
    # the servo reference at t interpolates the commands at t - dead_time - dt: one command cycle
    # of the fine interpolation is part of the lag, so sample k + 1 at period dt shows what the
    # commands asked for at k * dt - dead_time at every period. Compared on the common 24 ms grid.
    runs = {}
    for dt in PERIODS:
        robot = ManutecR3(dt=dt)
        t = np.arange(int(round(2.4 / dt)) + 2) * dt
        run = robot.execute(robot.home + _quintic(t))
        stride = int(round(0.024 / dt))
        runs[dt] = run.true[1::stride][:100], run.measured[1::stride][:100]
    resolution = ManutecR3().resolution
    # linear interpolation of the commands errs by at most max|u''| dt² / 8 (5.77 A / T² for the
    # quintic): 1.8e-5 rad on joint 6 at 12 ms; the servo passes it on about 1:1. On top, the P
    # loop works on encoder counts: a reference that crosses a count a servo period earlier or
    # later moves the arm by a fraction of a count more or less.
    interpolation = 5.78 * np.abs(AMPLITUDE) / DURATION**2 * 0.012**2 / 8
    for dt in (0.004, 0.012):
        true, measured = runs[dt]
        true_8, measured_8 = runs[0.008]
        np.testing.assert_array_less(np.abs(true - true_8).max(axis=0), interpolation + 2 * resolution)
        np.testing.assert_array_less(np.abs(measured - measured_8).max(axis=0), interpolation + 2 * resolution + 1e-12)
    assert np.ptp(runs[0.008][0], axis=0).min() > 0.1  # the arm did move


@pytest.mark.parametrize("dt", PERIODS)
def test_a_step_first_moves_the_links_dead_time_after_it_was_sent_at_every_period(dt):
    p = ManutecR3Parameters().replace(speed_max=100.0, acceleration_max=1e5, dt=dt)
    robot = ManutecR3(p)
    t = np.arange(int(round(0.2 / dt)) + 1) * dt
    sent = 0.048  # s, a sample time at every period
    for j in range(6):
        u = np.tile(robot.home, (t.size, 1))
        u[t >= sent - 1e-12, j] += 0.02
        true = robot.execute(u).true[:, j]
        moved = np.abs(true - true[0]) > 1e-9
        react = sent + p.dead_time[j]  # the reference starts to move one servo period later
        assert not moved[t <= react + 1e-12].any(), f"joint {j}"
        assert moved[t >= react + 0.004 - 1e-12].all(), f"joint {j}"


def test_the_period_and_the_dead_times_are_kept_apart():
    p = ManutecR3(dt=0.012).parameters
    assert (p.dt, p.substeps, p.servo_period) == (0.012, 12, 0.001)
    np.testing.assert_array_equal(p.dead_time, [0.016, 0.024, 0.016, 0.024, 0.016, 0.024])  # seconds, not cycles
    np.testing.assert_array_equal(p.dead_time_steps, [16, 24, 16, 24, 16, 24])
    assert repr(ManutecR3(dt=0.004)) == "ManutecR3(dt=4 ms, payload=15 kg, seed=0, dead_time=(16, 24, 16, 24, 16, 24) ms)"
