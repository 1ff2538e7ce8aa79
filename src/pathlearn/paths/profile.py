"""Time scaling of a curve: a speed profile that starts and stops at rest with limited jerk."""

from __future__ import annotations

import numpy as np

from .._validation import as_positive, check_samples


def cycloidal_profile(length: float, speed: float, accel: float, dt: float) -> np.ndarray:
    """Arc length ``s(t_k)`` (m) at ``t_k = k dt`` for a rest-to-rest motion over ``length``.

    Speed rises along a cycloid ``v(t) = v (t/T - sin(2 pi t/T) / 2 pi)`` over ``T = 2 v / accel``
    (peak acceleration ``accel``, bounded jerk ``2 pi accel / T``), cruises at ``speed`` and falls
    symmetrically. When ``length`` is too short to reach ``speed`` the cruise speed is lowered.
    The last sample is exactly ``length``.

    Parameters
    ----------
    length : float, m
    speed : float, m/s
    accel : float, m/s²
    dt : float, s
        Sample period, no default here; the path shapes pass theirs (default 0.008 s, the
        Manutec r3's). For a robot path it must be the robot's command period ``robot.dt``: a
        path at another period is refused downstream, and resampling is explicit.

    Returns
    -------
    (n_samples,) m

    Raises
    ------
    ValueError
        A non-positive or non-numeric argument, or more than
        :data:`pathlearn._validation.MAX_SAMPLES` samples (refused before allocating).
    """
    length = as_positive("length", length)
    speed = as_positive("speed", speed)
    accel = as_positive("accel", accel)
    dt = as_positive("dt", dt)
    # the ramp covers speed * T / 2 = speed**2 / accel; two ramps must fit in the length
    speed = min(speed, np.sqrt(length * accel))
    T = 2.0 * speed / accel
    ramp = speed * T / 2.0
    cruise = (length - 2.0 * ramp) / speed
    total = 2.0 * T + cruise
    n = check_samples("dt", np.ceil(total / dt) + 1, what=f"samples for {total:.4g} s of motion every {dt:g} s")
    t = np.arange(n) * dt

    def ramp_up(tau):
        x = np.clip(tau, 0.0, T) / T
        return speed * T * (x**2 / 2.0 - (1.0 - np.cos(2.0 * np.pi * x)) / (4.0 * np.pi**2))

    s = np.where(
        t < T,
        ramp_up(t),
        np.where(t < T + cruise, ramp + speed * (t - T), length - ramp_up(total - t)),
    )
    s[-1] = length
    return np.clip(s, 0.0, length)
