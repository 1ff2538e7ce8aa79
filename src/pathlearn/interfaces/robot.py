"""The one interface every robot is reached through, simulated or real.

Learning code depends only on :class:`PositionControlledRobot` and :class:`Run`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .._validation import as_signal, as_vector, check_dt, check_period, readonly
from ..errors import LimitError, ShapeError
from .series import TimeSeries


def _frozen_series(fresh: np.ndarray, dt: float) -> TimeSeries:
    """``fresh`` (an array nobody else holds, e.g. from ``as_signal``) made read-only, carrying
    the period ``dt`` (s); no copy."""
    fresh.setflags(write=False)
    return TimeSeries(fresh, dt)


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits of what may be commanded.

    Parameters
    ----------
    position_min, position_max : (n_joints,) rad
    speed : (n_joints,) rad/s, largest allowed ``|du/dt|`` between two commands
    acceleration : (n_joints,) rad/s², largest allowed ``|d²u/dt²|`` (second difference / dt²)
    """

    position_min: np.ndarray
    position_max: np.ndarray
    speed: np.ndarray
    acceleration: np.ndarray

    def __post_init__(self):
        lo = as_vector("position_min", self.position_min, item="joint")
        n = lo.size
        hi = as_vector("position_max", self.position_max, size=n, item="joint")
        if np.any(hi <= lo):
            j = int(np.argmax(hi <= lo))
            raise ValueError(f"position_max: joint {j} has position_max {hi[j]} <= position_min {lo[j]}")
        for name, value in (("speed", self.speed), ("acceleration", self.acceleration)):
            v = as_vector(name, value, size=n, item="joint")
            if np.any(v <= 0):
                raise ValueError(f"{name}: expected positive limits, got {v}")
            object.__setattr__(self, name, readonly(v))
        object.__setattr__(self, "position_min", readonly(lo))
        object.__setattr__(self, "position_max", readonly(hi))

    @property
    def n_joints(self) -> int:
        return self.position_min.size

    def check(self, commands, dt: float, *, name: str = "commands", owner: str = "dt") -> np.ndarray:
        """Validate joint commands against these limits and return them as a fresh array.

        Parameters
        ----------
        commands : (n_samples, n_joints) rad, one row every ``dt`` seconds (a
            :class:`~pathlearn.TimeSeries` must carry ``dt``; a bare array is taken at ``dt``)
        dt : float, s
        name, owner : str, what ``commands`` and ``dt`` are called in error messages

        Raises
        ------
        ShapeError, NonFiniteError
            Wrong shape or NaN/inf, naming the sample and joint.
        PeriodError
            ``commands`` carry another period than ``dt``.
        LimitError
            A position, speed (first difference) or acceleration (second difference) outside the
            limits, naming the sample, the joint, the value and the limit.
        """
        dt = check_dt("dt", dt)
        check_period(name, commands, dt, owner=owner)
        u = as_signal(name, commands, n_joints=self.n_joints)
        tol = 1e-9
        for bound, sign, word in ((self.position_min, -1.0, "below position_min"), (self.position_max, 1.0, "above position_max")):
            bad = sign * (u - bound) > tol
            if bad.any():
                k, j = np.argwhere(bad)[0]
                raise LimitError(f"{name}: sample {k}, joint {j} is {u[k, j]:.6g} rad, {word} {bound[j]:.6g} rad")
        for order, rate, over in self.rates(u, dt):
            if over.any():
                k, j = np.argwhere(over)[0]
                limit, unit, word = (self.speed, "rad/s", "speed") if order == 1 else (self.acceleration, "rad/s²", "acceleration")
                raise LimitError(
                    f"{name}: the {word} from sample {k} to {k + order} on joint {j} is {abs(rate[k, j]):.6g} {unit}, above the limit {limit[j]:.6g} {unit}"
                )
        return u

    def violations(self, commands: np.ndarray, dt: float) -> np.ndarray:
        """(n_samples, n_joints) bool: the samples involved in a speed or acceleration above the
        limits, by the same arithmetic as :meth:`check` (``commands`` already validated)."""
        u = np.asarray(commands, dtype=np.float64)
        bad = np.zeros(u.shape, dtype=bool)
        for order, _, over in self.rates(u, dt):
            for shift in range(order + 1):
                bad[shift : shift + over.shape[0]] |= over
        return bad

    def rates(self, u: np.ndarray, dt: float):
        """Yield ``(order, rate, over)`` for speed (order 1) and acceleration (order 2) of
        commands ``u`` (n_samples, n_joints) rad already validated: ``rate`` the differences of
        that order over ``dt**order`` and ``over`` where they exceed the limit (the arithmetic of
        :meth:`check`)."""
        for order, limit in ((1, self.speed), (2, self.acceleration)):
            if u.shape[0] > order:
                rate = np.diff(u, n=order, axis=0) / dt**order
                yield order, rate, np.abs(rate) > limit * (1 + 1e-9)


@dataclass(frozen=True)
class Run:
    """One execution of joint commands, all arrays ``(n_samples, n_joints)`` in rad.

    The arrays are read-only :class:`~pathlearn.TimeSeries` carrying ``dt``, so that whatever
    is computed from them knows their period; arrays given that carry another period are refused.

    Attributes
    ----------
    dt : float, s, command and measurement period
    command : what was sent; row k at time ``k * dt``
    measured : what the joint encoders reported at time ``k * dt`` (motor side, divided by the
        gear ratio)
    true : link-side joint angles at time ``k * dt``, or ``None`` for a real robot
    wrench : (n_samples, 6) N and N m, or ``None`` (no force/torque sensor)
        What a wrist force/torque sensor read at time ``k * dt``: columns 0-2 the force (N) and
        3-5 the torque (N m, about the flange origin, i.e. the origin of the last DH frame) that
        the tool exerts on the robot's flange, both in world axes (base frame, z up).
    """

    dt: float
    command: np.ndarray
    measured: np.ndarray
    true: np.ndarray | None = None
    wrench: np.ndarray | None = None

    def __post_init__(self):
        dt = check_dt("dt", self.dt)
        object.__setattr__(self, "dt", dt)
        for name in ("command", "measured", "true", "wrench"):
            check_period(name, getattr(self, name), dt, owner="the run's dt")
        command = as_signal("command", self.command)
        measured = as_signal("measured", self.measured, n_joints=command.shape[1])
        if measured.shape != command.shape:
            raise ShapeError(f"measured: expected shape {command.shape} like command, got {measured.shape}")
        object.__setattr__(self, "command", _frozen_series(command, dt))
        object.__setattr__(self, "measured", _frozen_series(measured, dt))
        if self.true is not None:
            true = as_signal("true", self.true, n_joints=command.shape[1])
            if true.shape != command.shape:
                raise ShapeError(f"true: expected shape {command.shape} like command, got {true.shape}")
            object.__setattr__(self, "true", _frozen_series(true, dt))
        if self.wrench is not None:
            wrench = as_signal("wrench", self.wrench, column="component")
            if wrench.shape != (command.shape[0], 6):
                raise ShapeError(f"wrench: expected shape ({command.shape[0]}, 6) (force N, torque N m per sample), got {wrench.shape}")
            object.__setattr__(self, "wrench", _frozen_series(wrench, dt))

    @property
    def n_samples(self) -> int:
        return self.command.shape[0]

    @property
    def n_joints(self) -> int:
        return self.command.shape[1]

    @property
    def time(self) -> np.ndarray:
        """(n_samples,) s, the sample instants."""
        return np.arange(self.n_samples) * self.dt


@runtime_checkable
class PositionControlledRobot(Protocol):
    """A robot driven by joint position commands at a fixed period, reading positions back.

    Attributes
    ----------
    n_joints : int
    dt : float, s, the command (and measurement) period
    limits : JointLimits, what may be commanded
    resolution : (n_joints,) rad, link-side size of one encoder count (0 if unknown)

    Robots may also publish ``noise_std`` ((n_joints,) rad, measurement noise), ``kinematics``
    and ``home``; identification and learning use them when present.

    ``execute(commands)`` sends ``(n_samples, n_joints)`` rad, one row every ``dt``, starting from
    rest at ``commands[0]``, and returns the :class:`Run`. It raises ``LimitError`` rather than
    send anything outside ``limits`` and ``PeriodError`` for commands that carry another period
    (a :class:`~pathlearn.TimeSeries`); a bare array is taken at ``dt``. ``limits.check(commands,
    dt)`` does both checks.
    """

    n_joints: int
    dt: float
    limits: JointLimits
    resolution: np.ndarray

    def execute(self, commands: np.ndarray) -> Run: ...
