"""The identification experiment: a slow motion with superposed stochastic excitation (sect. 3)."""

from __future__ import annotations

import numpy as np

from .._validation import as_count, as_seed, as_stride, as_vector, check_samples
from ..errors import ExcitationError, LimitError
from ..interfaces import JointLimits, TimeSeries

__all__ = ["training_motion", "SWEEP", "MIN_COUNTS"]

#: Amplitude of the slow back-and-forth motion, rad (about 3 degrees).
SWEEP = 0.05
#: Default excitation, in encoder counts; never fewer than MIN_COUNTS.
_DEFAULT_COUNTS, MIN_COUNTS = 50.0, 2.0
#: Default excitation relative to the robot's measurement noise, and its floor in rad.
_NOISE_FACTOR, _FLOOR = 10.0, 5e-4
#: Share of each speed / acceleration limit the motion may use.
_LIMIT_SHARE = 0.9
#: Share of the motion over which the excitation fades in and out.
_TAPER = 0.1


def _sweep(tau: np.ndarray) -> np.ndarray:
    """Back and forth once over ``tau`` in [0, 1], peak 1, zero speed and acceleration at both ends."""
    return (np.sin(2 * np.pi * tau) - 0.5 * np.sin(4 * np.pi * tau)) / (0.75 * np.sqrt(3.0))


def _excitation(n_knots: int, n_joints: int, rng: np.random.Generator) -> np.ndarray:
    """(n_knots, n_joints) random binary noise (±1, white), fading in and out.

    White at the learning period, so every tap of the model is excited up to that period's
    Nyquist frequency; the linear interpolation to the command period band-limits it. A binary
    signal carries the most power for given speed and acceleration limits (its second
    differences are at most 4, a Gaussian's peaks are several times larger).
    """
    white = rng.choice(np.array([-1.0, 1.0]), size=(n_knots, n_joints))
    n_fade = max(int(_TAPER * n_knots), 2)
    fade = np.ones(n_knots)
    ramp = 0.5 - 0.5 * np.cos(np.pi * np.arange(n_fade) / n_fade)
    fade[:n_fade] = ramp
    fade[n_knots - n_fade :] = ramp[::-1]
    fade[0] = fade[-1] = 0.0
    return white * fade[:, None]


def training_motion(robot, *, n_samples=200, period=None, amplitude=None, q0=None, seed=0) -> np.ndarray:
    """Commands for identification: a slow back-and-forth of every joint plus stochastic excitation.

    Each joint sweeps once ``±SWEEP`` rad around ``q0`` and back (starting and ending at rest at
    ``q0``) while random binary noise of amplitude ``±amplitude``, drawn at the learning
    ``period`` and interpolated linearly to the command period, is superposed and fades in and
    out. The paper identifies
    with about 200 samples at 16 ms from 8 ms commands (``period=0.016`` for an 8 ms robot).

    Parameters
    ----------
    robot : PositionControlledRobot
    n_samples : int
        Samples at the learning period (the motion lasts ``n_samples * period`` seconds).
    period : float, s, optional
        Learning (model) period, a multiple of ``robot.dt``; default ``robot.dt``.
    amplitude : float or (n_joints,) rad, optional
        Amplitude of the excitation. Default per joint: the largest of 50 encoder counts
        (``robot.resolution``), 10 times ``robot.noise_std`` when the robot publishes it, and
        0.5 mrad; then reduced (sweep and excitation together) until the motion uses at most 90 %
        of every speed and acceleration limit and stays inside the position limits.
    q0 : (n_joints,) rad, optional
        Centre of the motion; default ``robot.home`` if the robot has one, else the middle of the
        position limits.
    seed : int
        Seed of the excitation.

    Returns
    -------
    TimeSeries ((n_samples - 1) * period / robot.dt + 1, n_joints) rad carrying ``robot.dt``; it
    passes ``robot.limits.check``.

    Raises
    ------
    LimitError
        A given ``amplitude`` or ``q0`` that does not fit the limits.
    ExcitationError
        Limits so tight that the default excitation would be below 2 encoder counts.
    """
    for attr in ("n_joints", "dt", "limits", "resolution"):
        if not hasattr(robot, attr):
            raise TypeError(
                f"robot: expected a PositionControlledRobot (n_joints, dt, limits, resolution, execute), got {type(robot).__name__} without {attr!r}"
            )
    if not isinstance(robot.limits, JointLimits):
        raise TypeError(f"robot.limits: expected a pathlearn.JointLimits, got {type(robot.limits).__name__}")
    n = as_count("robot.n_joints", robot.n_joints, minimum=1)
    dt = robot.dt
    limits = robot.limits
    stride = as_stride("period", period, dt)
    n_knots = as_count("n_samples", n_samples, minimum=8)
    check_samples("n_samples", (n_knots - 1) * stride + 1, what="commands")
    seed = as_seed("seed", seed)
    if q0 is None:
        q0 = getattr(robot, "home", None)
    q0 = 0.5 * (limits.position_min + limits.position_max) if q0 is None else as_vector("q0", q0, size=n, item="joint")
    margin = np.minimum(q0 - limits.position_min, limits.position_max - q0)
    if np.any(margin <= 0):
        j = int(np.argmin(margin))
        raise LimitError(f"q0: joint {j} at {q0[j]:.6g} rad is not inside the position limits")

    resolution = as_vector("robot.resolution", robot.resolution, size=n, item="joint")
    noise = as_vector("robot.noise_std", getattr(robot, "noise_std", 0.0), size=n, item="joint")
    given = amplitude is not None
    if given:
        level = as_vector("amplitude", amplitude, size=n, item="joint")
        if np.any(level <= 0):
            raise ValueError(f"amplitude: expected positive values, got {level}")
    else:
        level = np.maximum.reduce([_DEFAULT_COUNTS * resolution, _NOISE_FACTOR * noise, np.full(n, _FLOOR)])

    rng = np.random.default_rng(seed)
    n_total = (n_knots - 1) * stride + 1
    fine = np.arange(n_total) / stride
    knots = np.arange(n_knots)
    excitation = np.stack([np.interp(fine, knots, col) for col in _excitation(n_knots, n, rng).T], axis=1)
    sweep = _sweep(fine / (n_knots - 1))[:, None] * np.minimum(SWEEP, 0.5 * margin)
    deviation = sweep + excitation * level

    scale = np.ones(n)
    for order, limit in ((1, limits.speed), (2, limits.acceleration)):
        peak = np.max(np.abs(np.diff(deviation, n=order, axis=0)), axis=0) / dt**order
        scale = np.minimum(scale, _LIMIT_SHARE * limit / np.maximum(peak, np.finfo(float).tiny))
    scale = np.minimum(scale, margin / np.maximum(np.max(np.abs(deviation), axis=0), np.finfo(float).tiny))
    if given and np.any(scale < 1):
        j = int(np.argmin(scale))
        raise LimitError(
            f"amplitude: joint {j}: an excitation of {level[j]:.3g} rad leaves the robot's limits; at most about {level[j] * scale[j]:.3g} rad fits"
        )
    counts = level * scale / np.where(resolution > 0, resolution, np.nan)
    if np.any(counts < MIN_COUNTS):  # joints of unknown resolution (nan) are not checked
        j = int(np.nanargmin(counts))
        raise ExcitationError(
            f"robot.limits: joint {j} cannot be excited by more than {counts[j]:.2g} encoder counts within its speed, "
            f"acceleration and position limits (need {MIN_COUNTS:g})"
        )
    commands = q0 + deviation * np.minimum(scale, 1.0)
    return TimeSeries(limits.check(commands, dt, name="training_motion"), dt)
