"""The one interface every robot is reached through, simulated or real.

Learning code depends only on :class:`PositionControlledRobot` and :class:`Run`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .._validation import as_count, as_signal, as_vector, check_dt, check_period, readonly
from ..errors import LimitError, ShapeError
from .series import TimeSeries


def _frozen_series(fresh: np.ndarray, dt: float) -> TimeSeries:
    """``fresh`` (an array nobody else holds, e.g. from ``as_signal``) made read-only, carrying
    the period ``dt`` (s); no copy."""
    fresh.setflags(write=False)
    return TimeSeries(fresh, dt)


#: The per-cycle fields of a Run recorded by a real controller's loop, and their kinds.
_CYCLE_FIELDS = {"received": "time", "latency": "time", "late": "bool", "missed": "count", "sequence": "count"}


def _cycle_series(name: str, value, kind: str, n: int, dt: float) -> TimeSeries:
    """``value`` as a read-only (n,) series of ``kind`` ("time": finite s, "bool", "count": int >= 0)."""
    check_period(name, value, dt, owner="the run's dt")
    arr = np.asarray(value)
    if arr.shape != (n,):
        raise ShapeError(f"{name}: expected shape ({n},), one value per row, got {arr.shape}")
    if kind == "bool":
        if arr.dtype != np.bool_:
            raise ValueError(f"{name}: expected booleans, got dtype {arr.dtype}")
        out = arr.copy()
    elif kind == "count":
        if not np.issubdtype(arr.dtype, np.integer) or (arr < 0).any():
            raise ValueError(f"{name}: expected integers >= 0, got {arr.dtype} values")
        out = arr.astype(np.int64)
    else:
        out = as_vector(name, arr)
    return _frozen_series(out, dt)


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
                raise ValueError(f"{name}: expected positive limits, got [{', '.join(f'{x:.6g}' for x in v)}]")
            object.__setattr__(self, name, readonly(v))
        object.__setattr__(self, "position_min", readonly(lo))
        object.__setattr__(self, "position_max", readonly(hi))

    @property
    def n_joints(self) -> int:
        return self.position_min.size

    def check(self, commands, dt: float, *, name: str = "commands", owner: str = "dt", from_rest: bool = False) -> np.ndarray:
        """Validate joint commands against these limits and return them as a fresh array.

        Parameters
        ----------
        commands : (n_samples, n_joints) rad, one row every ``dt`` seconds (a
            :class:`~pathlearn.TimeSeries` must carry ``dt``; a bare array is taken at ``dt``)
        dt : float, s
        name, owner : str, what ``commands`` and ``dt`` are called in error messages
        from_rest : bool, the commands start from rest at ``commands[0]``: the acceleration
            from rest into ``commands[1]`` is checked too (what a real robot, at rest before the
            first command, needs)

        Raises
        ------
        ShapeError, NonFiniteError
            Wrong shape or NaN/inf, naming the sample and joint.
        PeriodError
            ``commands`` carry another period than ``dt``.
        LimitError
            A position, speed (first difference) or acceleration (second difference) outside the
            limits, naming the sample, the joint, the value and the limit (also as the error's
            ``sample`` and ``joint``, from 0).
        """
        dt = check_dt("dt", dt)
        check_period(name, commands, dt, owner=owner)
        u = as_signal(name, commands, n_joints=self.n_joints)
        tol = 1e-9
        for bound, sign, word in ((self.position_min, -1.0, "below position_min"), (self.position_max, 1.0, "above position_max")):
            bad = sign * (u - bound) > tol
            if bad.any():
                k, j = np.argwhere(bad)[0]
                raise LimitError(f"{name}: sample {k}, joint {j} is {u[k, j]:.6g} rad, {word} {bound[j]:.6g} rad", sample=int(k), joint=int(j))
        rest = int(from_rest)
        for order, rate, over in self.rates(np.vstack([u[:1], u]) if from_rest else u, dt):
            if over.any():
                k, j = np.argwhere(over)[0]
                limit, unit, word = (self.speed, "rad/s", "speed") if order == 1 else (self.acceleration, "rad/s²", "acceleration")
                span = f"from rest at sample 0 to sample {k - rest + order}" if k < rest else f"from sample {k - rest} to {k - rest + order}"
                raise LimitError(
                    f"{name}: the {word} {span} on joint {j} is {abs(rate[k, j]):.6g} {unit}, above the limit {limit[j]:.6g} {unit}",
                    sample=int(k - rest + order),
                    joint=int(j),
                )
        return u

    def violations(self, commands: np.ndarray, dt: float, *, from_rest: bool = False) -> np.ndarray:
        """(n_samples, n_joints) bool: the samples involved in a speed or acceleration above the
        limits, by the same arithmetic as :meth:`check` (``commands`` already validated)."""
        u = np.asarray(commands, dtype=np.float64)
        if from_rest:
            u = np.vstack([u[:1], u])
        bad = np.zeros(u.shape, dtype=bool)
        for order, _, over in self.rates(u, dt):
            for shift in range(order + 1):
                bad[shift : shift + over.shape[0]] |= over
        return bad[int(from_rest) :]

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

    What a real controller's cycle loop recorded (``None``, or ``()`` and 0, for a simulator):

    received : (n_samples,) s, when the controller's packet of row ``k`` arrived (the
        adapter's monotonic clock, from row 0's)
    latency : (n_samples,) s, from that arrival to the reply carrying ``command[k]`` being sent
    late : (n_samples,) bool, the reply of row ``k`` was late: sent more than the adapter's
        ``late_after`` after the packet, or counted late by the controller (RSI's ``Delay``)
    missed : (n_samples,) int, controller cycles without a packet just before row ``k``
        (gaps in IPOC or seqno); the controller held its last set point during them
    sequence : (n_samples,) int, the controller's IPOC (RSI) or seqno (EGM) of row ``k``
    safety : tuple of ``(row, Action)``, each row where the safety layer
        (:mod:`pathlearn.robots.safety`) did anything but pass the proposed command on unchanged
        (rows ``-lead_in .. -1``: the lead-in); ``command`` holds what it sent
    lead_in : int, cycles sent before row 0 (approach to ``command[0]`` and hold there)
    """

    dt: float
    command: np.ndarray
    measured: np.ndarray
    true: np.ndarray | None = None
    wrench: np.ndarray | None = None
    received: np.ndarray | None = None
    latency: np.ndarray | None = None
    late: np.ndarray | None = None
    missed: np.ndarray | None = None
    sequence: np.ndarray | None = None
    safety: tuple = ()
    lead_in: int = 0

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
        n = command.shape[0]
        for name, kind in _CYCLE_FIELDS.items():
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _cycle_series(name, value, kind, n, dt))
        safety = tuple(self.safety)
        lead_in = as_count("lead_in", self.lead_in)
        for item in safety:
            if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], (int, np.integer)) and -lead_in <= item[0] < n):
                raise ValueError(f"safety: expected (row, action) pairs with {-lead_in} <= row < {n} (negative: in the lead-in), got {item!r}")
        object.__setattr__(self, "safety", safety)
        object.__setattr__(self, "lead_in", lead_in)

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

    Robots may also publish ``noise_std`` ((n_joints,) rad, measurement noise), ``kinematics``,
    ``home`` and ``starts_from_rest`` (True: the robot is at rest before ``commands[0]`` and
    limits the acceleration into ``commands[1]`` too, ``limits.check(commands, dt,
    from_rest=True)``, as the real controllers' adapters do; learning then keeps its commands
    startable from rest); identification and learning use them when present.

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
