"""The safety layer every real-robot adapter calls once per control cycle.

A pure function of (state, proposed command) -> (command to send, new state, what it did)::

    config = SafetyConfig(limits, dt, max_deviation=None, watchdog_cycles=10)
    state = SafetyState.at_rest(config, q)
    command, state, action = guard(config, state, proposed, nominal=None)

The sent sequence always stays within the position, speed and acceleration limits by the
arithmetic of :meth:`JointLimits.check` (speed = first difference / dt, acceleration = second
difference / dt²), including the two commands before the first call (``state.previous``,
``state.position``; a state from :meth:`SafetyState.at_rest` or :meth:`SafetyState.moving`,
which check it). Positions are kept within the limits exactly; speed and acceleration within
``JointLimits.check``'s relative tolerance of 1e-9, used only by rounding and by the snap to
rest when braking (at most 1e-10): a command whose rounding breaks a bound is moved back by a
few ulps, checked with the same arithmetic as ``JointLimits.check``. Per joint, with ``d = acceleration * dt`` (the largest speed change per
cycle):

- Stopping margin, exact in discrete time: braking from speed ``v`` at ``d`` per cycle covers
  ``D(v) = dt * sum_k max(v - k d, 0)`` after the step at ``v`` (about ``v²/(2a) - v dt/2``), so a
  speed ``v`` toward a limit is allowed only if ``u + D(|v|)`` stays inside it. Every sent state
  can therefore still stop inside the limits, and braking at ``d`` per cycle is always allowed.
- A finite proposal that is within all bounds, while the last command sent was the last
  proposal, is sent unchanged, bit for bit. Otherwise the speed is clamped into the allowed
  interval, aiming at the proposal as a target that keeps its latest speed (time-optimal
  approach, no overshoot on a target that stays): a jump becomes a ramp at the acceleration and
  speed limits that stops on the target; the proposal is sent again once caught up with.
- ``max_deviation`` from ``nominal``: the same stopping margin relative to the nominal, assuming
  the nominal keeps its latest speed. This is exact for a nominal at rest or at constant speed;
  a nominal that accelerates can leave the command behind (the command has no more acceleration
  than the nominal itself), and the position, speed and acceleration limits always win over the
  deviation bound. The action then says ``"deviation-exceeded"``.
- ``None`` (a missed or late cycle) or a non-finite proposal: every joint brakes at ``d`` per
  cycle to rest (straight to rest once the speed is within ``d (1 + 1e-10)``), then holds; the
  nominal is not followed meanwhile, so the deviation bound may be exceeded afterwards. After ``watchdog_cycles`` such cycles in a row the layer is
  stopped: it brakes and holds whatever comes, until :func:`rearm` (only at rest).

``guard`` is plain float arithmetic over the joints, a few microseconds for six
(``benchmarks/bench_safety.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .._validation import as_count, as_positive, as_vector
from ..errors import LimitError, NonFiniteError, ShapeError
from ..interfaces.robot import JointLimits

#: Relative slack (of the speed change per cycle) below which braking goes straight to rest
#: (the acceleration stays within JointLimits.check's relative tolerance of 1e-9).
_SNAP = 1e-10
#: Relative tolerance of JointLimits.check on speed and acceleration.
_RATE_TOL = 1e-9
#: Ulp corrections tried on a command whose rounding leaves the limits.
_NUDGES = 16


class Action(NamedTuple):
    """What :func:`guard` did in one cycle.

    Attributes
    ----------
    kind : ``"pass"`` (sent as proposed; its reasons are empty, or ``"deviation-exceeded"`` when
        the proposal was also all the limits allowed), ``"clamped"`` (changed to stay within the bounds),
        ``"braking"`` (no valid proposal: decelerating or holding at rest) or ``"stopped"`` (the
        watchdog tripped: braking or holding until :func:`rearm`; the adapter must raise).
    joints : tuple of int, the joints concerned: those not sent as proposed or beyond
        ``max_deviation`` (``"clamped"``, ``"pass"``), the
        non-finite ones (``"braking"`` for ``"non-finite"``), or all (missed, stopped).
    reasons : tuple of str, from ``"non-finite"``, ``"missed"``, ``"watchdog"``, ``"position"``,
        ``"speed"``, ``"acceleration"``, ``"deviation"`` (the bounds the proposal broke, each
        after the ones before it were applied), ``"deviation-exceeded"`` (the sent command is
        farther than ``max_deviation`` from the nominal, because the limits left no other choice)
        and ``"tracking"`` (the proposal is within the bounds, but the command is still catching
        up with it after a clamp: sending it would overshoot).
    """

    kind: str
    joints: tuple = ()
    reasons: tuple = ()


_PASS = Action("pass")


@dataclass(frozen=True)
class SafetyConfig:
    """What :func:`guard` enforces, checked at construction.

    Parameters
    ----------
    limits : JointLimits
    dt : float, s, the control period
    max_deviation : None, float or (n_joints,) rad >= 0, largest ``|command - nominal|`` per
        joint when a nominal is given (None: no nominal allowed)
    watchdog_cycles : int >= 1, consecutive missed or non-finite cycles after which the layer stops
    """

    limits: JointLimits
    dt: float
    max_deviation: np.ndarray | None = None
    watchdog_cycles: int = 10
    _joints: tuple = field(init=False, repr=False, compare=False, default=())
    _dev: tuple | None = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self):
        if not isinstance(self.limits, JointLimits):
            raise TypeError(f"limits: expected a JointLimits, got {type(self.limits).__name__}")
        n = self.limits.n_joints
        dt = as_positive("dt", self.dt)
        object.__setattr__(self, "dt", dt)
        object.__setattr__(self, "watchdog_cycles", as_count("watchdog_cycles", self.watchdog_cycles, minimum=1))
        dev = None
        if self.max_deviation is not None:
            dev = as_vector("max_deviation", self.max_deviation, size=n, item="joint")
            if np.any(dev < 0):
                j = int(np.argmax(dev < 0))
                raise ValueError(f"max_deviation: expected values >= 0 rad, got {dev[j]} for joint {j}")
            dev.setflags(write=False)
        object.__setattr__(self, "max_deviation", dev)
        lim = self.limits
        joints = tuple(
            (float(lim.position_min[j]), float(lim.position_max[j]), float(lim.speed[j]), float(lim.acceleration[j]), float(lim.acceleration[j]) * dt)
            for j in range(n)
        )
        object.__setattr__(self, "_joints", joints)
        object.__setattr__(self, "_dev", None if dev is None else tuple(float(x) for x in dev))

    @property
    def n_joints(self) -> int:
        return self.limits.n_joints


class SafetyState(NamedTuple):
    """What :func:`guard` remembers between cycles (immutable; each call returns a new one).

    Attributes
    ----------
    position : tuple of float, rad, the last sent command
    previous : tuple of float, rad, the one before (speed = (position - previous) / dt)
    target : tuple of float or None, the last finite proposal (None after a missed cycle)
    nominal : tuple of float or None, the last nominal given
    missed : int, consecutive missed or non-finite cycles
    stopped : bool, the watchdog tripped (the adapter must raise); see :func:`rearm`
    """

    position: tuple
    previous: tuple
    target: tuple | None = None
    nominal: tuple | None = None
    missed: int = 0
    stopped: bool = False

    @classmethod
    def at_rest(cls, config: SafetyConfig, q) -> SafetyState:
        """At rest at ``q`` ((n_joints,) rad, inside the position limits)."""
        return cls.moving(config, q, 0.0)

    @classmethod
    def moving(cls, config: SafetyConfig, q, speed) -> SafetyState:
        """At ``q`` ((n_joints,) rad) moving at ``speed`` ((n_joints,) rad/s, or a scalar): the
        previous command is ``q - speed * dt``. Raises ``LimitError`` unless the state is within
        the position and speed limits (both commands) and can still stop inside the position
        limits."""
        n = config.n_joints
        q = as_vector("q", q, size=n, item="joint")
        v = as_vector("speed", speed, size=n, item="joint")
        dt = config.dt
        for j, (lo, hi, vmax, _, d) in enumerate(config._joints):
            if not lo <= q[j] <= hi:
                raise LimitError(f"q: joint {j} is {q[j]:.6g} rad, outside the position limits [{lo:.6g}, {hi:.6g}] rad")
            if abs(v[j]) > vmax:
                raise LimitError(f"speed: joint {j} is {v[j]:.6g} rad/s, above the limit {vmax:.6g} rad/s")
            stop = q[j] + math.copysign(_braking_distance(abs(v[j]), d, dt), v[j])
            if not lo <= stop <= hi:
                raise LimitError(
                    f"speed: joint {j} at {q[j]:.6g} rad moving at {v[j]:.6g} rad/s cannot stop before the position limit (it would stop at {stop:.6g} rad)"
                )
        previous = q - v * dt
        for j, (lo, hi, *_) in enumerate(config._joints):
            if not lo <= previous[j] <= hi:
                raise LimitError(
                    f"speed: joint {j} at {q[j]:.6g} rad moving at {v[j]:.6g} rad/s was at {previous[j]:.6g} rad one cycle before, outside the position limits [{lo:.6g}, {hi:.6g}] rad"
                )
        return cls(tuple(q.tolist()), tuple(previous.tolist()))

    @property
    def at_rest_now(self) -> bool:
        """The last two commands are equal (speed 0)."""
        return self.position == self.previous


def rearm(state: SafetyState) -> SafetyState:
    """The stopped ``state`` re-armed (watchdog cleared); only at rest, else ``RuntimeError``."""
    if not state.at_rest_now:
        moving = [j for j, (p, pp) in enumerate(zip(state.position, state.previous)) if p != pp]
        raise RuntimeError(f"state: cannot re-arm while joints {moving} still move; keep calling guard until it holds at rest")
    return state._replace(target=None, missed=0, stopped=False)


def _braking_distance(v: float, d: float, dt: float) -> float:
    """Distance covered after a step at speed ``v`` >= 0 when braking by ``d`` per cycle."""
    m = int(v / d)
    return dt * (m * v - 0.5 * d * m * (m + 1))


def _overshoots(x: float, v: float, lo: float, hi: float, d: float, dt: float) -> bool:
    """Whether braking by ``d`` per cycle from ``x`` at speed ``v`` ends outside ``[lo, hi]``."""
    return x + _braking_distance(v, d, dt) > hi if v >= 0.0 else x - _braking_distance(-v, d, dt) < lo


def _stoppable_speed(budget: float, d: float, dt: float) -> float:
    """Largest speed ``v`` >= 0 with ``v dt + D(v) <= budget`` (``budget / dt`` if it is < 0:
    the speed that gets back to the bound in one cycle)."""
    if budget <= 0.0:
        return budget / dt
    # v dt + D(v) is convex piecewise linear, the max of the pieces h_m; invert near the right one
    m = int((math.sqrt(1.0 + 8.0 * budget / (d * dt)) - 1.0) * 0.5)
    b = budget / dt
    best = (b + 0.5 * d * m * (m + 1)) / (m + 1)
    k = m + 1
    best = min(best, (b + 0.5 * d * k * (k + 1)) / (k + 1))
    if m > 0:
        k = m - 1
        best = min(best, (b + 0.5 * d * k * (k + 1)) / (k + 1))
    return best


def _floats(name: str, value, n: int) -> list:
    if type(value) is np.ndarray and value.shape == (n,) and value.dtype == np.float64:
        return value.tolist()
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name}: expected a vector of {n} real numbers (rad), got {type(value).__name__}") from exc
    if arr.shape != (n,):
        raise ShapeError(f"{name}: expected shape ({n},), got shape {arr.shape}")
    return arr.tolist()


def _fit(u: float, p: float, step0: float, lo: float, hi: float, vmax: float, amax: float, dt: float, dt2: float) -> float:
    """``u`` moved by a few ulps if its rounding leaves the limits as JointLimits.check sees them."""
    for _ in range(_NUDGES):
        step = u - p
        s = step / dt
        a = (step - step0) / dt2
        if u > hi or s > vmax * (1 + _RATE_TOL) or a > amax * (1 + _RATE_TOL):
            u = math.nextafter(u, -math.inf)
        elif u < lo or s < -vmax * (1 + _RATE_TOL) or a < -amax * (1 + _RATE_TOL):
            u = math.nextafter(u, math.inf)
        else:
            break
    return u


def _brake(config: SafetyConfig, state: SafetyState, missed: int, stopped: bool, action: Action, nominal):
    dt = config.dt
    dt2 = dt**2
    out = []
    for (lo, hi, vmax, amax, d), p, pp in zip(config._joints, state.position, state.previous):
        step0 = p - pp
        v0 = step0 / dt
        if v0 > d * (1 + _SNAP):
            v = v0 - d
        elif v0 < -d * (1 + _SNAP):
            v = v0 + d
        else:
            out.append(p)
            continue
        out.append(_fit(p + v * dt, p, step0, lo, hi, vmax, amax, dt, dt2))
    return _result(out, state, None, nominal, missed, stopped, action)


def _result(out: list, state: SafetyState, target, nominal, missed: int, stopped: bool, action: Action):
    command = np.array(out)
    command.setflags(write=False)
    return command, SafetyState(tuple(out), state.position, target, nominal, missed, stopped), action


def guard(config: SafetyConfig, state: SafetyState, proposed, nominal=None):
    """One control cycle: the command to send, the new state and the :class:`Action`.

    Parameters
    ----------
    config : SafetyConfig
    state : SafetyState, from :meth:`SafetyState.at_rest`, :meth:`SafetyState.moving` or the
        previous call
    proposed : (n_joints,) rad, or None when no command came this cycle (missed or late); NaN or
        inf brakes like None
    nominal : (n_joints,) rad or None, the nominal path now, finite (needs ``max_deviation``);
        None: no deviation bound this cycle (and the next nominal is taken as starting at rest)

    Returns
    -------
    command : (n_joints,) rad, read-only, the command to send
    state : SafetyState, to pass to the next call
    action : Action

    Raises
    ------
    ShapeError, NonFiniteError, ValueError
        Wrong sizes, a non-finite nominal, or a nominal without ``max_deviation``: programming
        errors of the adapter, never the robot's doing.
    """
    n = config.n_joints
    if len(state.position) != n:
        raise ShapeError(f"state: expected a state of {n} joints, got {len(state.position)}")
    nom: tuple | None = None
    if nominal is not None:
        if config._dev is None:
            raise ValueError("nominal: given, but the config has no max_deviation")
        values = _floats("nominal", nominal, n)
        if not all(map(math.isfinite, values)):
            j = next(j for j, v in enumerate(values) if not math.isfinite(v))
            raise NonFiniteError(f"nominal: joint {j} is {values[j]} (expected a finite number)")
        nom = tuple(values)
    if state.stopped:
        return _brake(config, state, state.missed, True, Action("stopped", tuple(range(n)), ("watchdog",)), nom)
    x = None if proposed is None else _floats("proposed", proposed, n)
    if x is None or not all(map(math.isfinite, x)):
        missed = state.missed + 1
        if x is None:
            reason, joints = "missed", tuple(range(n))
        else:
            reason, joints = "non-finite", tuple(j for j, xj in enumerate(x) if not math.isfinite(xj))
        if missed >= config.watchdog_cycles:
            return _brake(config, state, missed, True, Action("stopped", tuple(range(n)), (reason, "watchdog")), nom)
        return _brake(config, state, missed, False, Action("braking", joints, (reason,)), nom)

    dt = config.dt
    dt2 = dt**2
    dev: tuple = config._dev or ()  # used only with a nominal
    prev_target = state.target
    prev_nom: tuple = state.nominal if state.nominal is not None else (nom or ())
    if (prev_target is None or prev_target == state.position) and _feasible(config, state, x, nom, prev_nom):
        sent = tuple(x)
        command = np.array(x)
        command.setflags(write=False)
        return command, SafetyState(sent, state.position, sent, nom, 0, False), _PASS
    out = x
    clamped = None
    for j, ((lo, hi, vmax, amax, d), p, pp, xj) in enumerate(zip(config._joints, state.position, state.previous, x)):
        step0 = p - pp
        v0 = step0 / dt
        vt = (xj - p) / dt
        # on track: the last command sent was the last proposal (or there was none)
        on_track = prev_target is None or prev_target[j] == p
        # fast path: the proposal within every bound, checked directly (no inversion)
        ok = on_track and abs(vt) <= vmax and abs(vt - v0) <= d and lo <= xj <= hi
        if ok:
            ok = xj + _braking_distance(vt, d, dt) <= hi if vt >= 0 else xj - _braking_distance(-vt, d, dt) >= lo
        if ok and nom is not None:
            w = (nom[j] - prev_nom[j]) / dt
            e = xj - nom[j]
            r = vt - w
            ok = abs(e) <= dev[j] and (e + _braking_distance(r, d, dt) <= dev[j] if r >= 0 else e - _braking_distance(-r, d, dt) >= -dev[j])
        if ok:
            ok = abs(((xj - p) - step0) / dt2) <= amax * (1 + _RATE_TOL) and abs((xj - p) / dt) <= vmax * (1 + _RATE_TOL)
        if ok:
            continue
        # the allowed speed interval: speed and acceleration (hard), position (hard, wins unless
        # rounding left no room), deviation (soft: the hard interval wins); the reasons are the
        # bounds the proposal's speed breaks, each after the ones before are applied
        why = []
        v1 = vt
        if abs(v1) > vmax:
            why.append("speed")
            v1 = math.copysign(vmax, v1)
        if abs(v1 - v0) > d:
            why.append("acceleration")
            v1 = min(max(v1, v0 - d), v0 + d)
        hl, hu = max(-vmax, v0 - d), min(vmax, v0 + d)
        pl_, pu = -_stoppable_speed(p - lo, d, dt), _stoppable_speed(hi - p, d, dt)
        if not pl_ <= v1 <= pu:
            why.append("position")
            v1 = min(max(v1, pl_), pu)
        hl, hu = _intersect(hl, hu, pl_, pu)
        if nom is not None:
            w = (nom[j] - prev_nom[j]) / dt
            rel = p - prev_nom[j]
            sl, su = w - _stoppable_speed(dev[j] + rel, d, dt), w + _stoppable_speed(dev[j] - rel, d, dt)
            if not sl <= v1 <= su:
                why.append("deviation")
            hl, hu = _intersect(hl, hu, sl, su)
        # aim at the proposal as a target that keeps its latest speed, stopping on it
        if prev_target is None:
            wx, gap = 0.0, xj - p
        else:
            wx, gap = (xj - prev_target[j]) / dt, prev_target[j] - p
        aim = wx + math.copysign(_stoppable_speed(abs(gap), d, dt), gap)
        if not why and hl <= vt <= hu and abs(vt - aim) <= 1e-6 * d:
            uj = xj  # caught up with the proposal
        else:
            uj = p + min(max(aim, hl), hu) * dt
        uj = _fit(uj, p, step0, lo, hi, vmax, amax, dt, dt2)
        exceeded = nom is not None and abs(uj - nom[j]) > dev[j] * (1 + _RATE_TOL) + 1e-12
        if exceeded:
            why.append("deviation-exceeded")
        elif uj == xj:
            continue
        if clamped is None:
            out, clamped, reasons = list(x), [], set[str]()
        out[j] = uj
        clamped.append(j)
        reasons.update(why or ("tracking",))
    if clamped is None:
        action = _PASS
    else:
        order = ("speed", "acceleration", "position", "deviation", "deviation-exceeded", "tracking")
        kind = "clamped" if any(out[j] != x[j] for j in clamped) else "pass"  # "pass": sent as proposed, but beyond max_deviation
        action = Action(kind, tuple(clamped), tuple(r for r in order if r in reasons))
    return _result(out, state, tuple(x), nom, 0, False, action)


def _feasible(config: SafetyConfig, state: SafetyState, x: list, nom, prev_nom) -> bool:
    """Every joint of ``x`` within all bounds (the common case, without inverting anything)."""
    dt = config.dt
    dt2 = dt * dt
    for (lo, hi, vmax, amax, d), p, pp, xj in zip(config._joints, state.position, state.previous, x):
        step = xj - p
        vt = step / dt
        if not (lo <= xj <= hi and -vmax <= vt <= vmax and abs((step - (p - pp)) / dt2) <= amax):
            return False
        if _overshoots(xj, vt, lo, hi, d, dt):
            return False
    if nom is None:
        return True
    for (_, _, _, _, d), p, xj, nj, nj0, dj in zip(config._joints, state.position, x, nom, prev_nom, config._dev or ()):
        e = xj - nj
        r = (xj - p) / dt - (nj - nj0) / dt
        if not -dj <= e <= dj:
            return False
        if _overshoots(e, r, -dj, dj, d, dt):
            return False
    return True


def _intersect(hl: float, hu: float, sl: float, su: float) -> tuple[float, float]:
    """[hl, hu] ∩ [sl, su], or the point of [hl, hu] nearest to [sl, su] if they do not meet."""
    if su < hl:
        return hl, hl
    if sl > hu:
        return hu, hu
    return max(hl, sl), min(hu, su)
