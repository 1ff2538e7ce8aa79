"""Static calibration with an external TCP sensor: how far the gears bend under gravity, over the workspace.

Gears that bend under gravity hold the links short of where the motors (and their encoders) put
them, by an amount that depends on the pose. One training path shows that deflection only near its
own poses; the feedforward's static term (``Feedforward(static="gravity")``) carries it to paths
elsewhere only as far as the training path determines it. A *static calibration* measures it
where the paths will go: the robot moves through a set of poses (:func:`calibration_poses`,
:func:`calibration_motion`) and rests at each while the sensor looks; at rest the encoder TCP
``FK(q_enc)`` and the sensed TCP ``p`` differ by the deflection alone,

.. math:: FK(q_{enc}) - p \\approx J(q_{enc})\\,\\delta,\\qquad \\delta = q_{enc} - q_{link},

(no dynamics, and no clock: a clock error moves no sample of a TCP at rest).
:func:`static_deflection` returns one such offset per rest, which ``Feedforward.fit(...,
deflection=...)`` turns into the prior of the static term's coefficients.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import as_count, as_positive, as_signal, check_samples, readonly
from ..errors import LimitError, ShapeError
from ..interfaces import Run, TimeSeries
from ..kinematics import Kinematics
from ..paths.profile import cycloidal_profile
from .align import align

__all__ = ["MIN_REST_SAMPLES", "SETTLE", "StaticDeflection", "calibration_motion", "calibration_poses", "static_deflection"]

#: Share of each joint's half range (from home) the calibration poses keep off the position limits.
_LIMIT_MARGIN = 0.1
#: s, how long after its command stops a rest counts as at rest (:func:`static_deflection`'s default).
SETTLE = 0.3
#: Fewest valid sensed rows a rest needs after :data:`SETTLE` (:func:`static_deflection`'s default).
MIN_REST_SAMPLES = 20


@dataclass(frozen=True)
class StaticDeflection:
    """The static deflection seen at the rests of a calibration run, one row per rest.

    Attributes
    ----------
    pose : (M, n_joints) rad, read-only, the encoder pose of each rest (its mean)
    offset : (M, 3) m, read-only, the encoder TCP ``FK(pose)`` minus the sensed TCP (the mean of
        the valid sensed rows of the rest): the deflection, in the base frame
    n_samples : (M,) int, read-only, the valid sensed rows each rest was averaged over
    unseen : int, rests of the run long enough to be used that are left out: the sensor saw fewer
        than the rows needed of them (out of its sight)
    """

    pose: np.ndarray
    offset: np.ndarray
    n_samples: np.ndarray
    unseen: int = 0

    def __post_init__(self):
        pose = as_signal("pose", self.pose, min_samples=1)
        offset = as_signal("offset", self.offset, n_joints=3, column="coordinate", min_samples=1)
        count = np.asarray(self.n_samples, dtype=np.int64)
        if offset.shape[0] != pose.shape[0] or count.shape != (pose.shape[0],):
            raise ShapeError(f"offset, n_samples: expected {pose.shape[0]} rows like pose, got {offset.shape[0]} and {count.shape}")
        for name, value in (("pose", pose), ("offset", offset), ("n_samples", count)):
            object.__setattr__(self, name, readonly(value))
        object.__setattr__(self, "unseen", as_count("unseen", self.unseen))

    @property
    def n_rests(self) -> int:
        return self.pose.shape[0]

    @property
    def distance(self) -> np.ndarray:
        """(M,) m, how far the deflection puts the TCP at each rest: ``|offset|``."""
        return np.linalg.norm(self.offset, axis=1)


def calibration_poses(robot, n_poses: int = 80, *, spread: float = 0.5, seed: int = 0) -> np.ndarray:
    """Random poses (n_poses, n_joints) rad for a static calibration of the simulated robot.

    Each joint is drawn uniformly within ``spread`` of its half range (half the span of its
    position limits) around ``robot.home`` (the middle of the limits without one), and kept
    10 % of the half range off the limits. On a real robot, use poses of the work cell instead
    (free of obstacles, the sensor in sight): the static term is then known where those poses are.
    """
    n_poses = as_count("n_poses", n_poses, minimum=1)
    spread = as_positive("spread", spread)
    if spread > 1.0:
        raise ValueError(f"spread: expected a share of the joints' half ranges in (0, 1], got {spread}")
    low, high = np.asarray(robot.limits.position_min, dtype=float), np.asarray(robot.limits.position_max, dtype=float)
    half = 0.5 * (high - low)
    home = getattr(robot, "home", None)
    centre = low + half if home is None else np.asarray(home, dtype=float)
    poses = centre + spread * half * np.random.default_rng(seed).uniform(-1.0, 1.0, (n_poses, half.size))
    return np.clip(poses, low + _LIMIT_MARGIN * half, high - _LIMIT_MARGIN * half)


def calibration_motion(robot, poses, *, dwell: float = 0.6, speed_fraction: float = 0.5) -> TimeSeries:
    """Commands (N, n_joints) rad at ``robot.dt`` that rest ``dwell`` s at each of ``poses``.

    The robot starts at rest at ``poses[0]``; between rests every joint moves on one straight line
    in joint space with a cycloidal speed profile (:func:`~pathlearn.paths.profile.cycloidal_profile`),
    timed so that no joint exceeds ``speed_fraction`` of its speed or acceleration limit.

    Parameters
    ----------
    robot : PositionControlledRobot (``dt``, ``limits``)
    poses : (M, n_joints) rad, inside the position limits
    dwell : float, s, the rest at each pose (the sensor's view of it; :func:`static_deflection`
        uses its part after ``settle``)
    speed_fraction : float in (0, 1]
    """
    dt, limits = float(robot.dt), robot.limits
    poses = as_signal("poses", poses, n_joints=len(limits.speed), min_samples=1)
    dwell = as_positive("dwell", dwell)
    speed_fraction = as_positive("speed_fraction", speed_fraction)
    if speed_fraction > 1.0:
        raise ValueError(f"speed_fraction: expected a share of the limits in (0, 1], got {speed_fraction}")
    outside = (poses < limits.position_min) | (poses > limits.position_max)
    if outside.any():
        k, j = np.argwhere(outside)[0]
        raise LimitError(
            f"poses: pose {k} puts joint {j} at {poses[k, j]:.4g} rad, outside its position limits [{limits.position_min[j]:.4g}, {limits.position_max[j]:.4g}] rad"
        )
    rest = max(int(round(dwell / dt)), 1)
    moves = [_move(start, end, speed_fraction * limits.speed, speed_fraction * limits.acceleration, dt) for start, end in zip(poses[:-1], poses[1:])]
    check_samples("poses", (rest * poses.shape[0] + sum(m.shape[0] for m in moves)) * poses.shape[1])
    pieces = [np.repeat(poses[:1], rest, axis=0)]
    for move, end in zip(moves, poses[1:]):
        pieces += [move, np.repeat(end[None], rest, axis=0)]
    commands = np.vstack(pieces)
    return TimeSeries(limits.check(commands, dt, name="calibration motion", from_rest=True), dt)


def _move(start: np.ndarray, end: np.ndarray, speed: np.ndarray, accel: np.ndarray, dt: float) -> np.ndarray:
    """The rows after ``start`` (at rest) of a cycloidal move to ``end`` (at rest) within ``speed``
    (rad/s) and ``accel`` (rad/s²) per joint, sampled at ``dt``: the continuous profile's peaks are
    the limits, and a move of a few samples, whose sampled acceleration overshoots its peak, is
    slowed until the sampled one keeps them too."""
    step = end - start
    moving = step != 0
    if not moving.any():
        return np.zeros((0, start.size))
    v = float(np.min(speed[moving] / np.abs(step[moving])))
    a = float(np.min(accel[moving] / np.abs(step[moving])))
    while True:
        s = cycloidal_profile(1.0, v, a, dt)
        padded = np.concatenate([[0.0, 0.0], s, [1.0, 1.0]])  # at rest before and after
        over = max(np.abs(np.diff(padded)).max() / (v * dt), np.abs(np.diff(padded, 2)).max() / (a * dt**2))
        if over <= 1.0 + 1e-9:
            return start + s[1:, None] * step
        v, a = v / over, a / over


def static_deflection(
    measurement, run: Run, kinematics: Kinematics, *, settle: float = SETTLE, min_samples: int = MIN_REST_SAMPLES, **align_options
) -> StaticDeflection:
    """The deflection at each rest of ``run`` (e.g. of :func:`calibration_motion`), from an
    external measurement of its TCP.

    A rest is a stretch where ``run.command`` stays constant; its rows from ``settle`` s after
    the command stopped to the end of the stretch are averaged: the encoder pose, and the encoder
    TCP minus the sensed one (the measurement resampled at the rows by
    :func:`~pathlearn.sensing.align`, given ``align_options``; only its valid rows). Rests with
    fewer than ``min_samples`` valid rows after ``settle`` are left out: too short, or, counted in
    ``unseen``, out of the sensor's sight.

    Parameters
    ----------
    measurement : pathlearn.TcpMeasurement, the sensor's view of ``run``. Not modified.
    run : pathlearn.Run, six joints. Not modified.
    kinematics : Kinematics, the robot's (``robot.kinematics``)
    settle : float, s, how long after the command stops the robot counts as at rest
    min_samples : int, fewest valid rows a rest needs

    Raises
    ------
    ValueError
        No rest of the run has ``min_samples`` rows after ``settle`` (``run: ...``), or the sensor
        saw ``min_samples`` of none of them (``measurement: ...``).
    """
    if not isinstance(run, Run):
        raise TypeError(f"run: expected a pathlearn.Run, got {type(run).__name__}")
    settle = as_positive("settle", settle)
    min_samples = as_count("min_samples", min_samples, minimum=1)
    alignment = align(measurement, run, kinematics, **align_options)
    command, encoders = np.asarray(run.command), np.asarray(run.measured)
    still = np.concatenate([[False], np.all(np.diff(command, axis=0) == 0.0, axis=1)])
    rows = np.arange(still.size)
    since = rows - np.maximum.accumulate(np.where(still, 0, rows))  # rows since the command last moved
    settled = since * float(run.dt) >= settle
    label = np.cumsum(~still)  # one label per stretch between moves
    long_enough = np.flatnonzero(np.bincount(label[settled], minlength=label[-1] + 1) >= min_samples)
    seen = np.bincount(label[settled & alignment.valid], minlength=label[-1] + 1)
    poses, offsets, counts = [], [], []
    for rest in long_enough[seen[long_enough] >= min_samples]:
        at = np.flatnonzero(settled & alignment.valid & (label == rest))
        q = encoders[at]
        poses.append(q.mean(axis=0))
        offsets.append(np.mean(kinematics.position(q) - alignment.position[at], axis=0))
        counts.append(at.size)
    if not long_enough.size:
        raise ValueError(f"run: no rest with {min_samples} valid sensed rows {settle:g} s after its command stopped (rests need the command constant)")
    if not poses:
        raise ValueError(
            f"measurement: saw none of the run's {long_enough.size} rests for {min_samples} rows from {settle:g} s after its command stopped "
            "(out of its sight? a measurement of another run?)"
        )
    return StaticDeflection(np.array(poses), np.array(offsets), np.array(counts), unseen=long_enough.size - len(poses))
