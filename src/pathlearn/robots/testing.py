"""Simulated robot controllers for tests: the controller's side of KUKA RSI and ABB EGM over UDP.

:class:`RsiController` and :class:`EgmController` play the robot controller against a PC-side
adapter, driving a simulated robot (a :class:`pathlearn.sim.ManutecR3`, or anything with ``.dt``
(s), ``.n_joints`` (6) and ``.stepper(q0)`` returning an object with ``.measured`` and
``.step(u)``) one command cycle per packet::

    robot = pl.sim.ManutecR3(dt=0.004)
    with RsiController(robot, port=49152) as ctrl:   # the controller process is up and sending
        ...                                          # the adapter under test binds port 49152
    ctrl.status().late, ctrl.log().measured          # still there after the with block

Each controller runs in its own process (``multiprocessing`` "spawn", the robot pickled to the
child at construction), so its timing does not share the adapter's interpreter; the parent asks
it for :meth:`~RsiController.status` and :meth:`~RsiController.log` through a pipe.

One cycle (``k = 0, 1, ...``): the controller sends one datagram with the encoders at ``t_k``
and the set point in force, waits for the PC's reply until the cycle's deadline, takes the new
set point from it (or holds the last one: the cycle is late), and steps the simulated robot
with it from ``t_k`` to ``t_{k+1}``. The log's row ``k`` is that cycle.

- RSI: ``rsi_wire.format_rob(ipoc, actual=encoders, set_point=start pose, delay=late count)``
  (ASPos is the start pose, as the public ROS-Industrial simulator sends it); the reply
  ``<Sen Type=sensor_type>`` must echo the packet's IPOC; absolute mode: the set point is the
  start pose plus the correction ``AK``. IPOC is :data:`FIRST_IPOC` in the start-up packet
  and advances by the cycle time in ms per cycle.
- EGM: ``egm_wire.encode_robot(seqno, tm, joints=encoders, planned=set point, mci_state,
  converged)``; the set point is the reply's ``planned.joints``. seqno is 0 in the start-up
  packet and advances by 1 per cycle, ``tm`` is ``seqno * dt`` in ms.

Replies. A datagram is a reply to the cycle's packet only if it is read after that packet was
sent: whatever already waits in the socket when a new packet is sent is older and is dropped
(counted in ``ignored``, or ``malformed``). Only datagrams from the PC's address count (the
socket is connected to it). Malformed datagrams (and, for RSI, another sensor ``Type``) are
counted in ``malformed`` and dropped; a later valid reply of the same cycle still counts. RSI
ignores replies echoing another IPOC (``ignored``); EGM cannot tell a reply from a stale one
(its sensor's seqno is the sensor's own), so in lockstep a surplus reply is taken as the next
cycle's. A cycle without a valid reply before its deadline is late: the set point is held and
the robot is still stepped (time goes on). RSI reports the late count as ``Delay``.

Two clocks.

- ``realtime=True``: one cycle per ``robot.dt`` on the wall clock (absolute deadlines on
  ``time.perf_counter``, sleeping then busy-waiting the last :data:`SPIN` s). The deadline of a
  reply is the next cycle's send. RSI takes the first reply echoing the current IPOC, EGM the
  newest valid reply before the deadline (the controller reads at its tick). If the machine
  stalls for more than a whole cycle the schedule is re-anchored at once (``overruns``) rather
  than catching up with a burst of packets.
- ``realtime=False`` (lockstep, for fast tests): the next packet as soon as a valid reply
  arrives; the deadline for a reply is :data:`LOCKSTEP_DEADLINE` (1 s, the ROS-Industrial RSI
  simulator's), so lockstep never counts a cycle late unless a reply really does not come (and
  then each late cycle costs that second).

Start-up. Until the first valid reply the controller's clock has not started: it re-sends its
start-up packet (the encoders at rest at the start pose, the start set point) every
``robot.dt`` (realtime) or every :data:`LOCKSTEP_RESEND` s (lockstep), moves nothing and counts
nothing late, for as long as it takes; so the adapter may bind its port after the controller
started (the ICMP port-unreachable errors this causes on loopback are ignored). The first
valid reply starts the clock and sets the held set point; cycle 0's packet follows (at once in
lockstep, one ``robot.dt`` after the last re-send in realtime). The start-up packet is not a
cycle: it has no log row and no fault applies to it.

What stops the motion (the controller stops stepping and sending, sets ``stopped_reason`` and
stays answerable until :meth:`~RsiController.stop`):

- RSI: the late count reaching ``late_limit``; a correction outside ``correction_limits``
  (AXISCORR, relative to the start pose; the reason names the axis and the value).
- EGM: ``timeout`` seconds (wall clock) without a valid reply since the last one (or since the
  clock started): its communication error, ``mci_state`` "error". ``max_speed_deviation``
  clamps the set point's change per cycle instead of stopping (``clamped`` counts the cycles).
- Both: a set point the simulated robot refuses (the stepper's
  :class:`~pathlearn.errors.LimitError`: position, speed, acceleration), with its message (EGM:
  ``mci_state`` "error"). The speed and acceleration are checked between the set points of
  consecutive replies: a late cycle's hold is the controller's doing, so the checks restart at
  the held set point: RSI as if at rest there (its PC learns of the late cycle from ``Delay``
  and can start again from rest), EGM at the held set point and at the next one, the catch-up
  (nothing tells its PC of the late cycle) (``step(u, restart=True, at_rest=...)``, for steppers that take
  it, as :class:`pathlearn.sim.manutec_r3.ManutecR3Stepper` does); positions are always
  checked. (A real controller's own monitoring may stop on such a jump; that is not simulated.)
- Both: an unexpected error in the controller process (the traceback is the reason);
  ``faults.silent_after``; :meth:`~RsiController.stop`.

Wire resolution. RSI carries 6 decimals of a degree: each value is rounded by at most 0.5e-6°,
and the adapter computes the correction from the start pose as reported (``ASPos``, rounded
too), so a set point lands within 2 x 0.5e-6° (1.75e-8 rad) of what the adapter meant. EGM
carries doubles (degrees): only the conversion's rounding, ~1e-15 rad. The controllers give the
simulated robot's stepper these as ``tolerance`` (:data:`RSI_TOLERANCE`,
:data:`EGM_TOLERANCE`), so a command computed exactly at a limit is not refused for the wire's
rounding. The same tolerance widens RSI's correction limits.

:class:`Faults` injects network faults by cycle number, for the adapter's fault tests.
"""

from __future__ import annotations

import abc
import inspect
import math
import multiprocessing
import pickle
import signal
import socket
import threading
import time
import traceback
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait

import numpy as np

from .._validation import as_count, as_positive, as_vector, readonly
from ..errors import LimitError
from . import egm_wire, rsi_wire

__all__ = [
    "RsiController",
    "EgmController",
    "Faults",
    "ControllerStatus",
    "ControllerLog",
    "RSI_TOLERANCE",
    "EGM_TOLERANCE",
    "FIRST_IPOC",
    "LOCKSTEP_DEADLINE",
    "LOCKSTEP_RESEND",
    "START_TIMEOUT",
    "CONVERGENCE",
]

#: rad: how far an RSI set point may be off what the adapter meant, 2 roundings of 0.5e-6° (the
#: correction and the reported start pose), plus 1e-12 rad for the degree conversions.
RSI_TOLERANCE = math.radians(2 * 0.5e-6) + 1e-12
#: rad: the same for EGM, whose doubles only suffer the degree conversions' rounding (~1e-15 rad).
EGM_TOLERANCE = 1e-12
#: IPOC of RSI's start-up packet (cycle k's is ``FIRST_IPOC + (k + 1) * dt_ms``).
FIRST_IPOC = 1_000_000
#: s: lockstep's deadline for a reply (the ROS-Industrial RSI simulator waits 1 s).
LOCKSTEP_DEADLINE = 1.0
#: s: lockstep's re-send period of the start-up packet.
LOCKSTEP_RESEND = 0.010
#: s: how long :meth:`start` waits for the controller process to be ready (a cold numba cache
#: compiles the simulator first, ~20 s; a warm one loads in about a second).
START_TIMEOUT = 120.0
#: rad: EGM's ``mciConvergenceMet`` is true when every joint's encoder is this close to the set
#: point (0.1°, as ABB's examples set the convergence criteria of EGMActJoint).
CONVERGENCE = math.radians(0.1)
#: s: the last part of each realtime wait is a busy wait (sleeps overshoot by ~0.1 ms).
SPIN = 0.0005
#: bytes read per datagram (larger than any wire format's limit, so oversized ones are seen).
_RECV = 65536
_LOG_BLOCK = 4096
_MAIN_HINT = (
    "; when started from a script, guard the script's code with `if __name__ == '__main__':` "
    "(the 'spawn' start method imports the main module in the new process)"
)
_REQUEST_TIMEOUT = 10.0


def _cycle_set(name: str, value, *, minimum: int = 0) -> frozenset[int]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise TypeError(f"faults.{name}: expected a set of cycle numbers, got {type(value).__name__} {value!r}")
    return frozenset(as_count(f"faults.{name}: cycle", k, minimum=minimum) for k in value)


@dataclass(frozen=True)
class Faults:
    """Network faults a simulated controller injects, each keyed by cycle number (0 = the first
    cycle after the clock started, the log's row 0; the start-up packet is never faulted).

    Parameters
    ----------
    silent_after : int or None
        After this many cycles the controller goes silent: it stops stepping and sending (as if
        the network or the controller died); the process stays up, ``status().silent`` is true.
    drop : set of int
        That cycle's packet is not sent: no reply can come, so the cycle is late (in lockstep
        without waiting the deadline); the robot still steps with the held set point and
        IPOC / seqno still advance.
    duplicate : set of int
        That cycle's packet is sent twice, back to back.
    reorder : set of int, cycles >= 1
        After cycle k's packet, cycle k-1's packet is sent again (a stale packet).
    delay : dict int -> float s
        That cycle's packet is sent that many seconds late (in realtime later packets keep
        their schedule, so a delay beyond ``dt`` delivers it after the next one); the reply's
        deadline does not move in realtime, and is the lockstep deadline after the late send.

    A dropped cycle may not also be duplicated, reordered or delayed.
    """

    silent_after: int | None = None
    drop: frozenset[int] = frozenset()
    duplicate: frozenset[int] = frozenset()
    reorder: frozenset[int] = frozenset()
    delay: dict[int, float] = field(default_factory=dict)

    def __post_init__(self):
        if self.silent_after is not None:
            object.__setattr__(self, "silent_after", as_count("faults.silent_after", self.silent_after))
        for name in ("drop", "duplicate", "reorder"):
            object.__setattr__(self, name, _cycle_set(name, getattr(self, name), minimum=1 if name == "reorder" else 0))
        if not isinstance(self.delay, dict):
            raise TypeError(f"faults.delay: expected a dict of cycle -> seconds, got {type(self.delay).__name__} {self.delay!r}")
        delay = {as_count("faults.delay: cycle", k): as_positive(f"faults.delay[{k!r}] (s)", s) for k, s in self.delay.items()}
        object.__setattr__(self, "delay", delay)  # a copy: the caller's dict may change, this does not
        for name in ("duplicate", "reorder", "delay"):
            both = self.drop & set(getattr(self, name))
            if both:
                raise ValueError(f"faults: cycle {min(both)} is in both drop and {name}; a dropped packet is not sent at all")


@dataclass(frozen=True)
class ControllerStatus:
    """What a simulated controller reports (``status()``).

    Attributes
    ----------
    protocol : str, "RSI" or "EGM"
    cycles : int, cycles completed since the clock started: the robot stepped once each with the
        cycle's set point, new or held (the log's rows)
    late : int, cycles without a valid reply before the deadline (RSI's ``Delay``)
    malformed : int, datagrams dropped as not a reply (undecodable, wrong size, for RSI another
        sensor ``Type``)
    ignored : int, well-formed replies not used: waiting before the packet was sent, echoing
        another IPOC (RSI), or beyond the one taken in a cycle
    clamped : int, EGM: cycles whose set point change was clamped to ``max_speed_deviation``
    sent, received : int, datagrams sent (start-up re-sends and faults included) and received
    overruns : int, realtime: cycles started more than a cycle late (the machine was busy)
    clock_started : bool, a valid reply to the start-up packet came
    running : bool, the controller is sending (waiting for the start-up reply or cycling)
    silent : bool, ``faults.silent_after`` took effect
    stopped_reason : str or None, why the motion stopped (None while running)
    mci_state : str or None, EGM: "running", "stopped" (after ``stop()``) or "error"; RSI: None
    """

    protocol: str
    cycles: int
    late: int
    malformed: int
    ignored: int
    clamped: int
    sent: int
    received: int
    overruns: int
    clock_started: bool
    running: bool
    silent: bool
    stopped_reason: str | None
    mci_state: str | None

    @property
    def state(self) -> str:
        """The controller's state: "waiting" (for the first reply), "running" or "stopped"."""
        if not self.running:
            return "stopped"
        return "running" if self.clock_started else "waiting"


@dataclass(frozen=True, eq=False)
class ControllerLog:
    """One row per controller cycle (the cycles the robot was stepped), read-only arrays.

    The controller keeps every row for the whole session (about 40 kB per second at 4 ms);
    :meth:`RsiController.log` copies them across the pipe.

    Attributes
    ----------
    dt : float s, the cycle time
    index : (n,) int64, the cycle's IPOC (RSI) or seqno (EGM)
    set_point : (n, 6) rad, what the robot was commanded in the cycle (from ``t_k`` to ``t_{k+1}``)
    measured : (n, 6) rad, the encoders the cycle's packet reported (at ``t_k``)
    true : (n, 6) rad, the link side at ``t_k`` (NaN for a robot whose stepper has no ``true``)
    late : (n,) bool, the cycle had no valid reply in time (its set point is the held one)
    """

    dt: float
    index: np.ndarray
    set_point: np.ndarray
    measured: np.ndarray
    true: np.ndarray
    late: np.ndarray

    def __post_init__(self):
        for name in ("index", "set_point", "measured", "true", "late"):
            getattr(self, name).setflags(write=False)

    def __reduce__(self):  # unpickled through __init__, so the arrays are read-only again
        return (ControllerLog, (self.dt, self.index, self.set_point, self.measured, self.true, self.late))

    def __len__(self) -> int:
        return int(self.index.shape[0])


class _Rows:
    """The child's growing log, in blocks of :data:`_LOG_BLOCK` rows."""

    def __init__(self, dt: float, n_joints: int):
        self.dt, self.n_joints = dt, n_joints
        self.blocks: list[tuple[np.ndarray, ...]] = []
        self.n = 0

    def append(self, index: int, set_point, measured, true, late: bool) -> None:
        i = self.n % _LOG_BLOCK
        if i == 0:
            n = self.n_joints
            self.blocks.append(
                (np.empty(_LOG_BLOCK, np.int64), np.empty((_LOG_BLOCK, n)), np.empty((_LOG_BLOCK, n)), np.empty((_LOG_BLOCK, n)), np.empty(_LOG_BLOCK, bool))
            )
        block = self.blocks[-1]
        block[0][i] = index
        block[1][i] = set_point
        block[2][i] = measured
        block[3][i] = true
        block[4][i] = late
        self.n += 1

    def freeze(self) -> ControllerLog:
        columns = []
        for c in range(5):
            parts = [block[c] for block in self.blocks]
            if parts:
                parts[-1] = parts[-1][: self.n - _LOG_BLOCK * (len(parts) - 1)]
                column = np.concatenate(parts)
            else:
                column = np.empty((0,) if c in (0, 4) else (0, self.n_joints), np.int64 if c == 0 else bool if c == 4 else np.float64)
            columns.append(column)
        return ControllerLog(self.dt, *columns)


class _StopRequested(Exception):
    pass


class _ParentGone(Exception):
    pass


class _Session(abc.ABC):
    """The controller's side of one session, in the child process (the protocols subclass it).

    Subclasses set ``protocol``, ``first_index``, ``index_step``, ``newest_wins`` and implement
    :meth:`_encode`, :meth:`_decode` (raises the wire's ``MalformedPacket``; returns None for a
    well-formed reply to another packet), :meth:`_take` (a reply's value -> set point, or None
    after stopping the motion), and may extend :meth:`_lockstep_deadline`, :meth:`_after_cycle`.
    """

    protocol = ""
    newest_wins = False
    malformed_errors: tuple[type[Exception], ...] = ()
    tolerance = 0.0
    mci_state: str | None = None

    #: after a late cycle's hold, the next set point is checked as starting from rest there
    restart_at_rest = True

    def __init__(self, conn, *, robot: bytes, start: np.ndarray, host: str, port: int, realtime: bool, faults: Faults):
        self._conn = conn
        self._robot = pickle.loads(robot)
        self.dt = float(self._robot.dt)
        self.dt_ms = int(round(self.dt * 1e3))
        self.first_index = 0
        self.index_step = 1
        self._start = start
        options = {"tolerance": self.tolerance} if _takes(self._robot.stepper, "tolerance") else {}
        self._stepper = self._robot.stepper(start, **options)
        self._restarts = _takes(self._stepper.step, "restart")
        self._after_hold = False  # the last cycle held its set point (EGM: the next restarts too)
        try:  # a first step on a throwaway copy loads what is compiled, so cycle 0 is on time
            pickle.loads(robot).stepper(start, **options).step(start)
        except Exception:
            pass  # the real stepper reports its own errors
        self._measured = np.array(self._stepper.measured, dtype=np.float64)
        self._true = self._read_true()
        self._set_point = start.copy()
        self._realtime = realtime
        self._faults = faults
        self._rows = _Rows(self.dt, start.shape[0])
        self._counts = dict.fromkeys(("late", "malformed", "ignored", "clamped", "sent", "received", "overruns"), 0)
        self._cycle = 0
        self._clock_started = False
        self._running = True
        self._silent = False
        self._stopped_reason: str | None = None
        self._outbox: list[tuple[float, int, bytes, int | None]] = []  # (due, order, datagram, cycle it opens or None)
        self._order = 0
        self._open = -1  # the cycle whose packet is the current one (-1: start-up)
        self._armed = False  # the current packet was sent: datagrams read now are its replies
        self._last_valid = 0.0  # perf_counter of the last valid reply
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind((host, 0))
        self._sock.connect((host, port))
        self._sock.setblocking(False)
        self.address = self._sock.getsockname()[:2]

    # ---- the protocol's hooks -------------------------------------------------------------

    @abc.abstractmethod
    def _encode(self, index: int) -> bytes:
        """This cycle's datagram to the PC."""

    @abc.abstractmethod
    def _decode(self, data: bytes, current: int):
        """The value a reply carries; raises the wire module's ``MalformedPacket``."""

    @abc.abstractmethod
    def _take(self, value, index: int) -> np.ndarray | None:
        """The set point (rad) from a decoded reply, or None to hold (the motion stopped)."""

    def _lockstep_deadline(self, sent: float) -> float:
        return sent + LOCKSTEP_DEADLINE

    def _after_cycle(self, late: bool, index: int) -> None:  # noqa: B027 (an optional hook: nothing by default)
        pass

    # ---- the session ----------------------------------------------------------------------

    def serve(self) -> None:
        """Run the session, then answer the pipe until stop() or the parent is gone."""
        try:
            try:
                self._run()
            except (_StopRequested, _ParentGone):
                raise
            except Exception:
                self._halt("internal error in the controller process:\n" + traceback.format_exc(), error=True)
            while True:
                self._serve_pipe(block=True)
        except _StopRequested:
            pass
        except _ParentGone:
            pass
        finally:
            self._sock.close()

    def _run(self) -> None:
        now = self._startup()
        faults = self._faults
        previous_packet: bytes | None = None
        t_k = now  # realtime: the cycle's send time on the wall clock
        while self._running:
            k = self._cycle
            if faults.silent_after is not None and k >= faults.silent_after:
                self._silent = True
                self._halt(f"faults.silent_after = {faults.silent_after}: the controller went silent after {k} cycles (a simulated fault)")
                return
            index = self.first_index + (k + 1) * self.index_step
            if self._realtime:
                self._collect(t_k, None)
                now = time.perf_counter()
                if now - t_k > self.dt:
                    self._counts["overruns"] += 1
                    t_k = now
                deadline = t_k + self.dt
            else:
                t_k = time.perf_counter()
            packet = self._encode(index)
            self._open, self._armed = k, False
            due = t_k + faults.delay.get(k, 0.0)
            if k not in faults.drop:
                self._queue(due, packet, k)
                if k in faults.duplicate:
                    self._queue(due, packet, None)
                if k in faults.reorder and previous_packet is not None:
                    self._queue(due, previous_packet, None)
            previous_packet = packet
            if not self._realtime:
                deadline = t_k if k in faults.drop else self._lockstep_deadline(due)
            value = self._collect(deadline, index, early=not self._realtime)
            late = value is None
            if late:
                self._counts["late"] += 1
            else:
                set_point = self._take(value, index)
                if set_point is None:  # the reply stopped the motion
                    return
                self._set_point = set_point
            if not self._step(index, late):
                return
            self._after_cycle(late, index)
            t_k = deadline if self._realtime else t_k

    def _startup(self) -> float:
        """Send the start-up packet until a valid reply; return when cycle 0 is to be sent."""
        index = self.first_index
        packet = self._encode(index)
        interval = self.dt if self._realtime else LOCKSTEP_RESEND
        send = time.perf_counter()
        self._open, self._armed = -1, False
        self._queue(send, packet, -1)
        while True:
            value = self._collect(send + interval, index, early=True)
            send += interval
            if value is not None:
                break
            now = time.perf_counter()
            if now - send > interval:  # the machine stalled: no burst of re-sends
                send = now
            self._queue(send, packet, None)
        self._clock_started = True
        self._last_valid = time.perf_counter()
        set_point = self._take(value, index)
        if set_point is not None:
            self._set_point = set_point
        return send if self._realtime else time.perf_counter()

    def _step(self, index: int, late: bool) -> bool:
        """Step the robot with the set point in force and log the cycle; False if refused.

        The rate checks restart at a held set point: the stop is the controller's doing, not the
        PC's (see :attr:`restart_at_rest` for the next set point)."""
        # without the PC knowing (EGM), the set point after the hold is the catch-up: restart there too
        restart, self._after_hold = late or self._after_hold, late and not self.restart_at_rest
        try:
            if self._restarts and restart:
                measured = self._stepper.step(self._set_point, restart=True, at_rest=self.restart_at_rest)
            else:
                measured = self._stepper.step(self._set_point)
        except LimitError as exc:
            self._halt(f"the simulated robot refused the set point: {exc}", error=True)
            return False
        self._rows.append(index, self._set_point, self._measured, self._true, late)
        self._measured = np.array(measured, dtype=np.float64)
        self._true = self._read_true()
        self._cycle += 1
        return True

    def _read_true(self) -> np.ndarray:
        true = getattr(self._stepper, "true", None)
        return np.full(self._start.shape[0], np.nan) if true is None else np.array(true, dtype=np.float64)

    def _halt(self, reason: str, *, error: bool = False) -> None:
        """Stop the motion: no more steps, no more datagrams."""
        if self._running:
            self._running = False
            self._stopped_reason = reason
            self._outbox.clear()
            if self.mci_state is not None:
                self.mci_state = "error" if error else "stopped"

    # ---- sending and receiving ------------------------------------------------------------

    def _queue(self, due: float, datagram: bytes, cycle: int | None) -> None:
        self._order += 1
        self._outbox.append((due, self._order, datagram, cycle))
        self._outbox.sort()
        self._flush()

    def _flush(self) -> None:
        now = time.perf_counter()
        while self._outbox and self._outbox[0][0] <= now:
            _, _, datagram, cycle = self._outbox.pop(0)
            if cycle == self._open and not self._armed:
                self._drain()  # what waits now predates this packet
                self._armed = True
            self._send(datagram)

    def _send(self, datagram: bytes) -> None:
        for _ in range(3):  # a refusal reports an earlier datagram's ICMP port unreachable
            try:
                self._sock.send(datagram)
            except ConnectionRefusedError:
                continue
            self._counts["sent"] += 1
            return

    def _datagrams(self):
        while True:
            try:
                data = self._sock.recv(_RECV)
            except (BlockingIOError, InterruptedError):
                return
            except ConnectionRefusedError:  # ICMP port unreachable: nobody listens yet
                continue
            self._counts["received"] += 1
            yield data

    def _drain(self) -> None:
        for data in self._datagrams():
            self._classify(data, None)

    def _classify(self, data: bytes, current: int | None):
        """The value of a valid reply to the packet ``current`` (None: no packet open), or None."""
        try:
            value = self._decode(data, -1 if current is None else current)
        except self.malformed_errors:
            self._counts["malformed"] += 1
            return None
        if value is None or current is None:
            self._counts["ignored"] += 1
            return None
        self._last_valid = time.perf_counter()
        return value

    def _collect(self, until: float, current: int | None, *, early: bool = False):
        """Send what is due and read replies until ``until`` (perf_counter s), answering the
        pipe meanwhile; return the value of the reply taken (None: none valid). ``early``:
        return at the first valid reply."""
        taken = None
        while True:
            self._flush()
            now = time.perf_counter()
            if now >= until:
                return taken
            wake = min(until, self._outbox[0][0]) if self._outbox else until
            if wake - now > SPIN:
                ready = wait([self._sock, self._conn], wake - now - SPIN if self._realtime else wake - now)
                if self._conn in ready:
                    self._serve_pipe()
            else:  # busy wait
                self._serve_pipe()
            for data in self._datagrams():
                value = self._classify(data, current if self._armed else None)
                if value is None:
                    continue
                if taken is not None and not self.newest_wins:
                    self._counts["ignored"] += 1
                    continue
                if taken is not None:
                    self._counts["ignored"] += 1
                taken = value
                if early:
                    return taken

    # ---- the pipe -------------------------------------------------------------------------

    def status(self) -> ControllerStatus:
        c = self._counts
        return ControllerStatus(
            protocol=self.protocol,
            cycles=self._cycle,
            late=c["late"],
            malformed=c["malformed"],
            ignored=c["ignored"],
            clamped=c["clamped"],
            sent=c["sent"],
            received=c["received"],
            overruns=c["overruns"],
            clock_started=self._clock_started,
            running=self._running,
            silent=self._silent,
            stopped_reason=self._stopped_reason,
            mci_state=self.mci_state,
        )

    def _serve_pipe(self, *, block: bool = False) -> None:
        while block or self._conn.poll():
            try:
                request = self._conn.recv()
            except (EOFError, OSError):
                raise _ParentGone from None
            if request == "status":
                self._conn.send(("status", self.status()))
            elif request == "log":
                self._conn.send(("log", self._rows.freeze()))
            elif request == "stop":
                self._halt("stopped by stop()")
                self._conn.send(("stop", (self.status(), self._rows.freeze())))
                raise _StopRequested


class _RsiSession(_Session):
    protocol = "RSI"
    restart_at_rest = True  # the PC sees the late cycle in Delay and starts again from rest
    malformed_errors = (rsi_wire.MalformedPacket,)
    tolerance = RSI_TOLERANCE

    def __init__(self, conn, *, sensor_type: str, late_limit: int, correction_limits: tuple[np.ndarray, np.ndarray], **common):
        super().__init__(conn, **common)
        self.first_index = FIRST_IPOC
        self.index_step = self.dt_ms
        self._sensor_type = sensor_type
        self._late_limit = late_limit
        self._lower, self._upper = correction_limits

    def _encode(self, index: int) -> bytes:
        # ASPos: the start pose, as the public ROS-Industrial simulator reports it (the set point
        # of the interpolator, without the RSI correction): a correction still active shows as
        # AIPos away from ASPos
        return rsi_wire.format_rob(index, self._measured, self._start, self._counts["late"])

    def _decode(self, data: bytes, current: int):
        ipoc, correction = rsi_wire.parse_sen(data, self._sensor_type)
        return correction if ipoc == current else None

    def _take(self, value, index: int) -> np.ndarray | None:
        low, high = value < self._lower - self.tolerance, value > self._upper + self.tolerance
        if low.any() or high.any():
            j = int(np.argmax(low | high))
            lo, hi = np.degrees(self._lower[j]), np.degrees(self._upper[j])
            self._halt(
                f"RSI: the correction on A{j + 1} is {np.degrees(value[j]):.6f}° ({value[j]:.6g} rad) at IPOC {index}, "
                f"outside the AXISCORR limits [{lo:.6f}°, {hi:.6f}°] from the start pose (correction_limits): motion stopped"
            )
            return None
        return self._start + value

    def _after_cycle(self, late: bool, index: int) -> None:  # noqa: B027 (an optional hook: nothing by default)
        if self._counts["late"] >= self._late_limit:
            self._halt(f"RSI: {self._counts['late']} late replies reached late_limit = {self._late_limit} (last IPOC {index}): motion stopped")


class _EgmSession(_Session):
    protocol = "EGM"
    restart_at_rest = False  # nothing tells the PC of a late cycle: the hold and the catch-up after it restart the checks
    newest_wins = True
    malformed_errors = (egm_wire.MalformedPacket,)
    tolerance = EGM_TOLERANCE

    def __init__(self, conn, *, timeout: float, max_speed_deviation: np.ndarray | None, **common):
        self.mci_state = "running"
        super().__init__(conn, **common)
        self._timeout = timeout
        self._max_step = None if max_speed_deviation is None else max_speed_deviation * self.dt

    def _encode(self, index: int) -> bytes:
        converged = bool(np.all(np.abs(self._set_point - self._measured) <= CONVERGENCE))
        tm = (index * self.dt_ms) & 0xFFFFFFFF
        return egm_wire.encode_robot(index & 0xFFFFFFFF, tm, self._measured, planned=self._set_point, mci_state="running", converged=converged)

    def _decode(self, data: bytes, current: int):
        return egm_wire.decode_sensor(data, self._start.shape[0])[1]

    def _take(self, value, index: int) -> np.ndarray | None:
        if self._max_step is None:
            return value
        change = value - self._set_point
        clipped = np.clip(change, -self._max_step, self._max_step)
        if (clipped != change).any():
            self._counts["clamped"] += 1
        return self._set_point + clipped

    def _lockstep_deadline(self, sent: float) -> float:
        return min(sent + LOCKSTEP_DEADLINE, self._last_valid + self._timeout)

    def _after_cycle(self, late: bool, index: int) -> None:  # noqa: B027 (an optional hook: nothing by default)
        waited = time.perf_counter() - self._last_valid
        if late and waited >= self._timeout:
            self._halt(f"EGM: no valid reply for {waited:.3g} s (timeout {self._timeout:g} s, last seqno {index}): communication error", error=True)


_SESSIONS: dict[str, type[_Session]] = {"RSI": _RsiSession, "EGM": _EgmSession}


def _takes(function, keyword: str) -> bool:
    """Whether ``function`` accepts the keyword argument ``keyword``."""
    try:
        return keyword in inspect.signature(function).parameters
    except (TypeError, ValueError):
        return False


def _child(conn, protocol: str, config: dict) -> None:
    """The controller process: set up, report ready (or the traceback), serve."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle (it calls stop())
    try:
        session = _SESSIONS[protocol](conn, **config)
    except BaseException:
        conn.send(("error", traceback.format_exc()))
        conn.close()
        return
    conn.send(("ready", session.address))
    session.serve()
    conn.close()


def _start_pose(robot, start) -> np.ndarray:
    """The controller's start pose (6,) rad: ``start``, by default ``robot.home`` (zeros for a robot without one)."""
    if start is None:
        start = getattr(robot, "home", np.zeros(6))
    return as_vector("start", start, size=6, item="joint")


class _Controller:
    """What both simulated controllers share: validation, the process, the pipe."""

    protocol = ""

    def __init__(self, robot, port, *, host, start, realtime, faults, options: dict):
        name = type(self).__name__
        for attribute in ("dt", "n_joints", "stepper"):
            if not hasattr(robot, attribute):
                raise TypeError(
                    f"robot: expected a simulated robot with .dt, .n_joints and .stepper(q0) (e.g. pathlearn.sim.ManutecR3), got {type(robot).__name__} without .{attribute}"
                )
        dt = as_positive("robot.dt", robot.dt)
        if abs(dt * 1e3 - round(dt * 1e3)) > 1e-6:
            raise ValueError(f"robot.dt: expected a whole number of milliseconds (the controller's clock counts ms), got {dt!r} s")
        if robot.n_joints != 6:
            raise ValueError(f"robot.n_joints: expected 6 (the wire formats carry six axes), got {robot.n_joints!r}")
        port = as_count("port", port, minimum=1)
        if port > 65535:
            raise ValueError(f"port: expected a UDP port 1..65535, got {port}")
        if not isinstance(host, str):
            raise TypeError(f"host: expected an IPv4 address or host name (str), got {type(host).__name__} {host!r}")
        try:
            address = socket.gethostbyname(host)
        except OSError as exc:
            raise ValueError(f"host: cannot resolve {host!r} to an IPv4 address ({exc})") from None
        start = _start_pose(robot, start)
        limits = getattr(robot, "limits", None)
        if limits is not None:
            out = (start < limits.position_min - 1e-9) | (start > limits.position_max + 1e-9)
            if out.any():
                j = int(np.argmax(out))
                raise LimitError(
                    f"start: joint {j} is {start[j]:.6g} rad, outside the robot's position limits [{limits.position_min[j]:.6g}, {limits.position_max[j]:.6g}] rad"
                )
        if not isinstance(realtime, bool):
            raise TypeError(f"realtime: expected True or False, got {type(realtime).__name__} {realtime!r}")
        if faults is None:
            faults = Faults()
        elif not isinstance(faults, Faults):
            raise TypeError(f"faults: expected a pathlearn.robots.testing.Faults or None, got {type(faults).__name__}")
        try:
            robot_bytes = pickle.dumps(robot)
        except Exception as exc:
            raise TypeError(f"robot: must be picklable to run in the controller process; pickling a {type(robot).__name__} failed: {exc}") from None
        self.robot = robot
        self.dt = dt
        self.pc_address = (address, port)
        self.start_pose = readonly(start)
        self.realtime = realtime
        self.faults = faults
        self._name = name
        self._config = {"robot": robot_bytes, "start": start, "host": address, "port": port, "realtime": realtime, "faults": faults, **options}
        self._process: multiprocessing.process.BaseProcess | None = None
        self._conn: Connection | None = None
        self._address: tuple[str, int] | None = None
        self._status: ControllerStatus | None = None
        self._log: ControllerLog | None = None
        self._stopped = False
        self._died: str | None = None
        self._lock = threading.Lock()

    def __repr__(self) -> str:
        clock = "realtime" if self.realtime else "lockstep"
        state = "stopped" if self._stopped else "running" if self._process is not None else "not started"
        return f"{self._name}(to {self.pc_address[0]}:{self.pc_address[1]}, dt={1e3 * self.dt:g} ms, {clock}, {state})"

    @property
    def pid(self) -> int | None:
        """The controller process's id while it runs (for tests that kill it), else None."""
        return None if self._process is None else self._process.pid

    @property
    def address(self) -> tuple[str, int]:
        """(host, port) of the controller's own UDP socket (where it sends from and the PC's
        replies go), known once started (kept after :meth:`stop`); RuntimeError before."""
        if self._address is None:
            raise RuntimeError(f"{self._name}: not started, its socket is not bound yet")
        return self._address

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc_info) -> None:
        self.stop()

    def start(self):
        """Spawn the controller process and return once it is ready (its socket bound, the
        simulated robot at rest at the start pose, the start-up packet about to go out).
        Returns the controller. A second call while running does nothing; a stopped
        controller cannot be started again.

        Raises
        ------
        RuntimeError
            The process failed (with its traceback), died, or was not ready within
            :data:`START_TIMEOUT` s; or the controller was stopped before.
        """
        if self._process is not None:
            return self
        if self._stopped:
            raise RuntimeError(f"{self._name}: a controller runs once; it was stopped, make a new one")
        context = multiprocessing.get_context("spawn")
        conn, child_conn = context.Pipe(duplex=True)
        process = context.Process(target=_child, args=(child_conn, self.protocol, self._config), name=f"pathlearn-{self.protocol}-controller", daemon=True)
        process.start()
        child_conn.close()
        self._process, self._conn = process, conn
        try:
            failure = self._wait_ready(process, conn)
        except BaseException:  # e.g. Ctrl-C while waiting: leave no process behind
            self._shutdown()
            self._stopped = True
            raise
        if failure is None:
            return self
        self._shutdown()
        self._stopped = True
        raise RuntimeError(f"{self._name}: {failure}")

    def _wait_ready(self, process, conn) -> str | None:
        """None once the child reported ready, else what went wrong."""
        deadline = time.monotonic() + START_TIMEOUT
        failure = None
        while failure is None:
            if conn.poll(0.05):
                try:
                    kind, payload = conn.recv()
                except (EOFError, OSError):
                    process.join(5.0)
                    failure = f"the controller process died while starting (exit code {process.exitcode}; its stderr says why){_MAIN_HINT}"
                    break
                if kind == "ready":
                    self._address = (payload[0], int(payload[1]))
                    return None
                failure = f"the controller process failed to start:\n{payload}"
            elif not process.is_alive():
                failure = f"the controller process died while starting (exit code {process.exitcode}; its stderr says why){_MAIN_HINT}"
            elif time.monotonic() > deadline:
                failure = f"the controller process was not ready within {START_TIMEOUT:g} s"
        return failure

    def stop(self) -> None:
        """Stop the motion and the process (joined, terminated if it does not exit). Keeps the
        last status and log. Idempotent."""
        with self._lock:
            if self._process is None:
                return
            try:
                self._status, self._log = self._exchange("stop")
            except (EOFError, OSError, RuntimeError):
                pass  # it died or hangs: the last status and log fetched stay
            self._shutdown()
            self._stopped = True

    def _shutdown(self) -> None:
        process, conn = self._process, self._conn
        self._process = self._conn = None
        if process is None:
            return
        process.join(5.0)
        if process.is_alive():
            process.terminate()
            process.join(2.0)
        if process.is_alive():
            process.kill()
            process.join()
        if conn is not None:
            conn.close()

    def _exchange(self, request: str):
        """Send ``request`` and return the child's answer to it; answers to earlier requests
        (left unread when an exception such as KeyboardInterrupt interrupted a call) are skipped."""
        conn = self._conn
        if conn is None:
            raise RuntimeError(f"{self._name}: not running")
        conn.send(request)
        while True:
            if not conn.poll(_REQUEST_TIMEOUT):
                raise RuntimeError(f"{self._name}: the controller process did not answer within {_REQUEST_TIMEOUT:g} s")
            kind, answer = conn.recv()
            if kind == request:
                return answer

    def _request(self, what: str):
        with self._lock:
            if self._died is not None:
                raise RuntimeError(f"{self._name}: {self._died}")
            if self._process is None:
                cached = self._status if what == "status" else self._log
                if cached is None:
                    raise RuntimeError(f"{self._name}: not started; use `with {self._name}(...) as ctrl:` or ctrl.start()")
                return cached
            try:
                answer = self._exchange(what)
            except (EOFError, OSError):
                process = self._process
                process.join(1.0)
                self._died = f"the controller process died (exit code {process.exitcode})"
                self._shutdown()
                self._stopped = True
                raise RuntimeError(f"{self._name}: {self._died}") from None
            if what == "status":
                self._status = answer
            else:
                self._log = answer
            return answer

    def status(self) -> ControllerStatus:
        """The controller's :class:`ControllerStatus`; after :meth:`stop`, the last one.

        Raises RuntimeError before :meth:`start` and once the process died unexpectedly.
        """
        return self._request("status")

    def log(self) -> ControllerLog:
        """The :class:`ControllerLog` of every cycle so far; after :meth:`stop`, the last one.

        Raises RuntimeError before :meth:`start` and once the process died unexpectedly.
        """
        return self._request("log")


class RsiController(_Controller):
    """A simulated KUKA controller running RSI (XML over UDP, absolute axis corrections).

    Parameters
    ----------
    robot : pathlearn.sim.ManutecR3 or alike
        Simulated robot (``.dt`` s, a whole number of ms, the RSI cycle; ``.n_joints`` 6;
        ``.stepper(q0)``), copied to the controller process at construction.
    port : int, the PC's UDP port the controller sends to (its RSI configuration's port)
    host : str, the PC's address (default loopback); the controller binds an ephemeral port
        of this interface (:attr:`address`)
    start : (6,) rad, the start pose, at rest, reported as ``ASPos`` (default ``robot.home``, or
        zeros for a robot without one)
    realtime : bool, one cycle per ``robot.dt`` on the wall clock (default: lockstep)
    sensor_type : str, the ``Type`` the replies must carry (default "ImFree")
    late_limit : int >= 1, late cycles after which RSI stops the motion (default 100)
    correction_limits : (lower, upper), each (6,) or a scalar, rad from the start pose
        AXISCORR: a correction outside stops the motion. Default: the robot's position limits
        relative to the start pose (``robot.limits``), or ±π for a robot without limits.
    faults : Faults, optional, network faults to inject

    See the module's documentation for the cycle, the deadlines and what stops the motion.
    """

    protocol = "RSI"

    def __init__(
        self,
        robot,
        port=49152,
        *,
        host="127.0.0.1",
        start=None,
        realtime=False,
        sensor_type="ImFree",
        late_limit=100,
        correction_limits=None,
        faults=None,
    ):
        sensor_type = rsi_wire.SenderFormat(sensor_type).sensor_type  # its validation
        late_limit = as_count("late_limit", late_limit, minimum=1)
        start_vector = _start_pose(robot, start)
        if correction_limits is None:
            limits = getattr(robot, "limits", None)
            if limits is None:
                lower, upper = np.full(6, -np.pi), np.full(6, np.pi)
            else:
                lower, upper = limits.position_min - start_vector, limits.position_max - start_vector
        else:
            lower, upper = _correction_limits(correction_limits)
        options = {"sensor_type": sensor_type, "late_limit": late_limit, "correction_limits": (lower, upper)}
        super().__init__(robot, port, host=host, start=start_vector, realtime=realtime, faults=faults, options=options)
        self.sensor_type, self.late_limit = sensor_type, late_limit
        self.correction_limits = (readonly(lower), readonly(upper))


def _correction_limits(value) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise ValueError(f"correction_limits: expected (lower, upper), two (6,) vectors or scalars in rad from the start pose, got {value!r}")
    lower = as_vector("correction_limits[0] (lower)", value[0], size=6, item="axis")
    upper = as_vector("correction_limits[1] (upper)", value[1], size=6, item="axis")
    bad = (lower > 0) | (upper < 0) | (lower >= upper)
    if bad.any():
        j = int(np.argmax(bad))
        raise ValueError(
            f"correction_limits: axis A{j + 1} has lower {lower[j]:.6g} rad and upper {upper[j]:.6g} rad; expected lower <= 0 <= upper, lower < upper (the start pose, correction 0, inside)"
        )
    return lower, upper


class EgmController(_Controller):
    """A simulated ABB controller running EGM joint motion (protobuf over UDP).

    Parameters
    ----------
    robot : pathlearn.sim.ManutecR3 or alike
        Simulated robot (``.dt`` s, a whole number of ms, the EGM sample time; ``.n_joints`` 6;
        ``.stepper(q0)``), copied to the controller process at construction.
    port : int, the PC's UDP port the controller sends to (default 6511)
    host : str, the PC's address (default loopback); the controller binds an ephemeral port
        of this interface (:attr:`address`)
    start : (6,) rad, the start pose, at rest (default ``robot.home``, or zeros)
    realtime : bool, one cycle per ``robot.dt`` on the wall clock (default: lockstep)
    timeout : float s > 0, the communication timeout: this long without a valid reply raises
        EGM's communication error (``mci_state`` "error") and stops (default 1.0)
    max_speed_deviation : float or (6,) rad/s > 0, optional
        Clamps the set point's change per cycle to ``max_speed_deviation * dt`` (counted in
        ``status().clamped``). Default None: no clamp.
    faults : Faults, optional, network faults to inject

    See the module's documentation for the cycle, the deadlines and what stops the motion.
    """

    protocol = "EGM"

    def __init__(self, robot, port=6511, *, host="127.0.0.1", start=None, realtime=False, timeout=1.0, max_speed_deviation=None, faults=None):
        timeout = as_positive("timeout", timeout)
        deviation = None
        if max_speed_deviation is not None:
            deviation = as_vector("max_speed_deviation", max_speed_deviation, size=6, item="joint")
            if (deviation <= 0).any():
                j = int(np.argmax(deviation <= 0))
                raise ValueError(f"max_speed_deviation: joint {j} is {deviation[j]:g} rad/s, expected > 0 (or None for no clamp)")
        options = {"timeout": timeout, "max_speed_deviation": deviation}
        super().__init__(robot, port, host=host, start=start, realtime=realtime, faults=faults, options=options)
        self.timeout = timeout
        self.max_speed_deviation = None if deviation is None else readonly(deviation)
