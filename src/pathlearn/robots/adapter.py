"""What every real-controller adapter shares: the port, the controller's session, the cycle loop,
the approach move and ``execute(commands) -> Run``.

The robot drives the clock. The adapter binds its UDP port and answers every packet of the
controller at once from a loop in a process of its own (:mod:`._loop`), which runs from
:meth:`ControllerAdapter.connect` to :meth:`~ControllerAdapter.close`: during
:meth:`~ControllerAdapter.execute` with the prepared commands, between executes with the held
pose, so that the controller never times out, whatever the caller computes meanwhile. Every
command passes the safety layer (:func:`pathlearn.robots.safety.guard`) on its way to the wire.
A protocol (:class:`pathlearn.robots.KukaRsi`, :class:`pathlearn.robots.AbbEgm`) supplies only
how a datagram is decoded, how the session starts and how a reply is written; another UDP
protocol where the controller sends first fits by implementing :meth:`~ControllerAdapter._decode`,
:meth:`~ControllerAdapter._start` and :meth:`~ControllerAdapter._reply` (UR RTDE and FANUC
Stream Motion, where the PC speaks first or over TCP, would need their own transport).

Network input is hostile until parsed: datagrams are size-limited and decoded by the protocol's
wire module; packets from any address but the controller's (the sender of the first valid
packet of the session) are ignored; malformed, stale and duplicate packets are counted
(:attr:`ControllerAdapter.stats`) and never change a command. A session starts only with the
controller's axes at their set point (within 1e-3 rad) and inside the limits, and a controller
whose cycle differs from ``dt`` (its IPOC or time stamps over the first 25 packets) is refused.
"""

from __future__ import annotations

import abc
import logging
import math
import multiprocessing
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import as_count, as_positive, as_signal, as_vector, check_dt, check_period
from ..errors import LimitError, ShapeError
from ..interfaces.robot import JointLimits, Run
from . import _loop
from .safety import SafetyConfig

__all__ = ["ControllerError", "ControllerAdapter", "LinkStats", "Packet", "approach_path"]

log = logging.getLogger("pathlearn.robots")

#: rad: ``commands[0]`` this close to the held pose is started without an approach move.
APPROACH_TOLERANCE = 1e-6
#: Share of the speed and acceleration limits an approach move uses.
APPROACH_SHARE = 0.5
#: Most cycles ``commands[0]`` may be held before row 0.
MAX_HOLD = 50
#: Longest silence (s) a session may be given before the controller counts as gone.
MAX_TIMEOUT = 1.0
#: s: the longest controller cycle an adapter takes (RSI runs every 4 or 12 ms, EGM every few ms).
MAX_DT = 1.0
#: s the adapter's process may take to start (spawn an interpreter, import, bind).
_START_TIMEOUT = 60.0


class ControllerError(RuntimeError):
    """The controller did not connect, fell silent, stopped the motion, or the safety layer did.

    Attributes
    ----------
    run : Run or None, the rows recorded before the failure (None if there were none)
    last : Packet or None, the last valid packet of the controller
    """

    def __init__(self, message: str, *, run: Run | None = None, last: Packet | None = None):
        super().__init__(message)
        self.run = run
        self.last = last


@dataclass(frozen=True)
class Packet:
    """What one controller datagram says, in SI units (the protocol's decoder fills it).

    Attributes
    ----------
    index : int, IPOC (RSI, ms) or seqno (EGM), compared modulo 2**32
    measured : (n_joints,) rad, the measured joint positions
    set_point : (n_joints,) rad or None, the controller's set point (RSI ASPos, EGM planned)
    late_count : int or None, late replies the controller counted so far (RSI ``Delay``)
    state : str, "running", or the protocol's word for a controller that stopped the motion
    clock_ms : int or None, the controller's time stamp (EGM ``header.tm``), compared with ``dt``
    """

    index: int
    measured: np.ndarray
    set_point: np.ndarray | None = None
    late_count: int | None = None
    state: str = "running"
    clock_ms: int | None = None


@dataclass(frozen=True)
class LinkStats:
    """Counts of what the adapter received since :meth:`~ControllerAdapter.connect`.

    Attributes
    ----------
    packets : valid packets of the controller answered
    malformed : datagrams dropped because they did not decode (or came too long)
    foreign : datagrams from another address than the controller's, ignored
    duplicates : packets repeating the last index (answered with the same reply again where the
        protocol's reply names its packet, RSI; else dropped)
    stale : packets older than the last one (dropped unanswered)
    missed : controller cycles without a packet (index gaps)
    late : replies sent later than ``late_after``
    sessions : sessions started (a controller that fell silent and came back starts a new one)
    last_malformed : str or None, why the last malformed datagram was dropped
    """

    packets: int = 0
    malformed: int = 0
    foreign: int = 0
    duplicates: int = 0
    stale: int = 0
    missed: int = 0
    late: int = 0
    sessions: int = 0
    last_malformed: str | None = None


def approach_path(start, goal, limits: JointLimits, dt: float, *, share: float = APPROACH_SHARE) -> np.ndarray:
    """A move from rest at ``start`` to rest at ``goal``, all joints together.

    A quintic (minimum-jerk) profile whose duration is the smallest whole number of cycles at
    which no joint exceeds ``share`` of its speed or acceleration limit (peak speed ``1.875 d/T``,
    peak acceleration ``5.774 d/T²`` for a distance ``d`` in time ``T``); both poses inside the
    position limits, so the straight line between them is too.

    Parameters
    ----------
    start, goal : (n_joints,) rad
    limits : JointLimits
    dt : float, s
    share : float in (0, 1]

    Returns
    -------
    (m, n_joints) rad, the commands after ``start`` up to and including ``goal`` (m >= 1)
    """
    dt = check_dt("dt", dt)
    n = limits.n_joints
    p0 = as_signal("start", np.atleast_2d(start), n_joints=n)[0]
    p1 = as_signal("goal", np.atleast_2d(goal), n_joints=n)[0]
    for name, p in (("start", p0), ("goal", p1)):
        outside = (p < limits.position_min) | (p > limits.position_max)
        if outside.any():
            j = int(np.argmax(outside))
            raise LimitError(
                f"{name}: joint {j} is {p[j]:.6g} rad, outside the position limits [{limits.position_min[j]:.6g}, {limits.position_max[j]:.6g}] rad"
            )
    d = np.abs(p1 - p0)
    duration = max(float(np.max(1.875 * d / (share * limits.speed))), float(np.max(np.sqrt(5.7735 * d / (share * limits.acceleration)))))
    m = max(math.ceil(duration / dt - 1e-9), 1)
    tau = np.arange(1, m + 1) / m
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    rows = p0 + s[:, None] * (p1 - p0)
    rows[-1] = p1
    return rows


class ControllerAdapter(abc.ABC):
    """A :class:`pathlearn.PositionControlledRobot` behind a controller's UDP cycle loop.

    Subclasses implement the protocol; see the module's docstring. Use as a context manager
    (``with robot: ...``), or call :meth:`connect` and :meth:`close`; the first :meth:`execute`
    connects if needed. The cycle loop runs in a process of its own (started by
    :meth:`connect`), so that its replies never wait for the caller's Python work.

    Parameters
    ----------
    port : int, the UDP port to bind (0: any free one; see :attr:`port` after connecting)
    dt : float, s, the controller's cycle time (checked against the controller's time stamps
        over the first 25 packets of a session)
    limits : JointLimits, what may be commanded (n_joints from it)
    host : str, the local address to bind
    timeout : float, s, at most 1: silence after which a session counts as lost (and a running
        execute ends with :class:`ControllerError`)
    connect_timeout : float, s, how long :meth:`connect` waits for the controller's first packet
    max_deviation : None, float or (n_joints,) rad: the safety layer's bound on ``|command -
        nominal|`` (the nominal is the planned path with ``feedforward``, else the commands)
    watchdog_cycles : int, missed or non-finite proposals in a row after which the safety layer
        stops (the execute then fails; :meth:`rearm` once at rest)
    hold_cycles : int, 0 to 50, cycles ``commands[0]`` is held before row 0
    approach : bool, default for :meth:`execute`'s ``approach``
    late_after : float, s, a reply sent later than this after its packet counts as late
        (default half a cycle)
    resolution, noise_std : (n_joints,) rad or scalar, what identification should assume of the
        encoders (0: unknown)
    home : (n_joints,) rad or None, the centre of :func:`pathlearn.training_motion`
    kinematics : a :class:`pathlearn.kinematics.Kinematics` or None, for Cartesian errors
    """

    #: the robot is at rest before ``commands[0]``: ``execute`` checks the acceleration into
    #: ``commands[1]`` too, and ``learn_path`` keeps its commands startable from rest
    starts_from_rest = True
    #: rad: how far the wire's rounding can move what the controller applies from the command
    #: (the safety layer keeps that much inside the limits, so that the rounded value is within them)
    wire_quantum = 0.0
    #: bytes a datagram of this protocol may have (longer ones are dropped unparsed)
    max_datagram = 4096
    #: whether a duplicate packet gets the same reply again: only where the reply names the
    #: packet it answers (RSI echoes IPOC); otherwise the controller could take it for the next cycle's
    answer_duplicates = False
    _malformed: type[Exception] = ValueError

    def __init__(
        self,
        port: int,
        dt: float,
        limits: JointLimits | None,
        *,
        host: str = "0.0.0.0",
        timeout: float = 0.5,
        connect_timeout: float = 10.0,
        max_deviation=None,
        watchdog_cycles: int = 10,
        hold_cycles: int = 25,
        approach: bool = True,
        late_after: float | None = None,
        resolution=0.0,
        noise_std=0.0,
        home=None,
        kinematics=None,
    ):
        if not isinstance(limits, JointLimits):
            raise TypeError(f"limits: expected the robot's pathlearn.JointLimits (what may be commanded), got {type(limits).__name__}")
        self.port = as_count("port", port)
        if self.port > 65535:
            raise ValueError(f"port: expected a UDP port 0..65535, got {port}")
        if not isinstance(host, str):
            raise TypeError(f"host: expected an address as a str, got {type(host).__name__}")
        self.host = host
        self.dt = check_dt("dt", dt)
        if self.dt > MAX_DT:
            raise ValueError(f"dt: expected a controller cycle of at most {MAX_DT:g} s, got {dt} s")
        self.limits = limits
        self.n_joints = limits.n_joints
        self.timeout = as_positive("timeout", timeout)
        if self.timeout > MAX_TIMEOUT:
            raise ValueError(f"timeout: expected at most {MAX_TIMEOUT} s of silence before giving up, got {timeout} s")
        self.connect_timeout = as_positive("connect_timeout", connect_timeout)
        self.safety = SafetyConfig(_within_wire(limits, self.wire_quantum, self.dt), self.dt, max_deviation=max_deviation, watchdog_cycles=watchdog_cycles)
        self.hold_cycles = as_count("hold_cycles", hold_cycles)
        if self.hold_cycles > MAX_HOLD:
            raise ValueError(f"hold_cycles: expected at most {MAX_HOLD} cycles, got {hold_cycles}")
        if not isinstance(approach, bool):
            raise TypeError(f"approach: expected True or False, got {approach!r}")
        self.approach = approach
        self.late_after = 0.5 * self.dt if late_after is None else as_positive("late_after", late_after)
        n = self.n_joints
        self.resolution = _joint_vector("resolution", resolution, n)
        self.noise_std = _joint_vector("noise_std", noise_std, n)
        self.home = None if home is None else _joint_vector("home", home, n)
        self.kinematics = kinematics
        self._process: Any = None
        self._conn: Any = None
        self._shared: _loop.Shared | None = None
        self._jobs = 0  # executes sent to the loop so far

    def __getstate__(self):  # what the loop's process gets: the configuration, no process handles
        state = self.__dict__.copy()
        state.update(_process=None, _conn=None, _shared=None, kinematics=None)
        return state

    # -- the protocol (subclasses) -------------------------------------------------------------

    @abc.abstractmethod
    def _decode(self, data: bytes) -> Packet:
        """The :class:`Packet` of a datagram; raises the wire module's ``MalformedPacket``."""

    @abc.abstractmethod
    def _start(self, packet: Packet) -> np.ndarray:
        """A session starts with ``packet``: prepare the replies; return the pose to hold (n,) rad.
        Raise ``MalformedPacket`` if it cannot start a session."""

    @abc.abstractmethod
    def _reply(self, packet: Packet, command: np.ndarray) -> bytes:
        """The reply to ``packet`` carrying ``command`` (n,) rad."""

    def _cycles(self, advance: int) -> float:
        """Controller cycles between two packets whose indices differ by ``advance`` > 0 (a whole
        number when the controller's cycle is ``dt``)."""
        return float(advance)

    def _silence_hint(self, last: Packet | None, repeating: bool) -> str:
        """What to check when the controller fell silent, from its last packet, or when it kept
        ``repeating`` that packet (it takes none of the replies) ("" if nothing to add)."""
        return "; check that its replies reach it (firewall, the reply address and port)" if repeating else ""

    # -- lifecycle -----------------------------------------------------------------------------

    def __enter__(self):
        return self.connect()

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001  (interpreter shutdown)
            pass

    @property
    def connected(self) -> bool:
        """A controller session is running (its packets are being answered)."""
        return self._process is not None and self._process.is_alive() and self._shared is not None and self._shared.session.is_set()

    @property
    def stats(self) -> LinkStats:
        """What was received since :meth:`connect` (a snapshot; zeros before)."""
        if self._shared is None:
            return LinkStats()
        counts = dict(zip(_loop.COUNTERS, self._shared.counts))
        return LinkStats(**counts, last_malformed=_loop.read_text(self._shared.last_malformed))

    def connect(self):
        """Start the cycle loop's process, bind the port and wait for the controller's first valid packet.

        Returns the adapter. Raises :class:`ControllerError` if no valid packet came within
        ``connect_timeout`` (the port is then released) and ``OSError`` if the port cannot be bound.
        """
        name = type(self).__name__
        try:
            if self._process is None:
                self._start_process(name)
            assert self._shared is not None
            if not self._shared.session.wait(self.connect_timeout):
                why = _loop.read_text(self._shared.problem) or self.stats.last_malformed
                raise ControllerError(
                    f"{name}: no valid packet from the controller on UDP port {self.port} within {self.connect_timeout:g} s"
                    + (f" (last problem: {why})" if why else "; is the controller sending to this address and port?")
                )
        except BaseException:  # a timeout, a failed start, Ctrl-C: nothing left running, the port released
            self.close()
            raise
        return self

    def _start_process(self, name: str) -> None:
        ctx = multiprocessing.get_context("spawn")
        shared = _loop.Shared(ctx, self.n_joints)
        conn, child = ctx.Pipe()
        process = ctx.Process(target=_loop.serve, args=(self, child, shared), name=f"{name}:{self.port}", daemon=True)
        self._process, self._conn, self._shared = process, conn, shared  # close() cleans up from here on
        process.start()
        child.close()
        try:
            ready = conn.poll(_START_TIMEOUT)
            message = conn.recv() if ready else None
        except EOFError:
            message = None
        if message is None:
            raise ControllerError(
                f"{name}: the cycle loop's process did not start (exit code {process.exitcode}); when started from a script, guard the"
                " script's code with `if __name__ == '__main__':` (the 'spawn' start method imports the main module in the new process)"
            )
        if message[0] == "failed":
            raise OSError(message[1], message[2])
        self.port = message[1]

    def close(self) -> None:
        """Stop answering and release the port (a running execute ends with ControllerError)."""
        process, conn = self._process, self._conn
        self._process = self._conn = None
        if process is None:
            return
        try:
            conn.send(("close",))
        except OSError:
            pass
        process.join(5.0)
        if process.is_alive():
            process.terminate()
            process.join()
        conn.close()
        if self._shared is not None:
            self._shared.session.clear()

    def rearm(self) -> None:
        """Clear a safety stop: the loop re-arms the safety layer as soon as it holds at rest
        (an execute sent after this waits for it)."""
        self._request(("rearm",))

    def _request(self, message) -> None:
        if self._conn is None:
            raise ControllerError(f"{type(self).__name__}: not connected (call connect())")
        self._conn.send(message)

    # -- execute -------------------------------------------------------------------------------

    def execute(self, commands, *, feedforward=None, forces=None, approach: bool | None = None) -> Run:
        """Send joint commands, one per controller cycle, and return what was measured.

        The commands must be feasible from rest at ``commands[0]`` (the acceleration into
        ``commands[1]`` counts): a robot at rest cannot start at speed.

        Parameters
        ----------
        commands : (N, n_joints) rad, one row every ``dt``. With ``feedforward``, the planned
            path instead, and the commands sent are the filter's output.
        feedforward : a fitted :class:`pathlearn.Feedforward` or None. Given, it runs online in the
            cycle loop (its :meth:`~pathlearn.Feedforward.stream`, with its lookahead: command
            ``k`` is computed after row ``k - 1`` is sent, from the planned path up to sample
            ``k + lookahead``, held at its end). The sent commands equal
            ``feedforward.apply(commands)`` where the safety layer left them alone; to check them
            against the limits before anything moves, run ``execute(feedforward.apply(commands))``.
        forces : (N, n_joints) N m, the predicted joint forces the filter's force taps need
        approach : bool or None (the adapter's ``approach``): if ``commands[0]`` is farther than
            1e-6 rad from the held pose, first move there (:func:`approach_path`, at half the
            speed and acceleration limits; not part of the returned rows, counted in
            ``Run.lead_in``), else raise ``LimitError``.

        Returns
        -------
        Run with ``command`` as sent (after the safety layer), ``measured`` as received, and the
        cycle fields ``received``, ``latency``, ``late``, ``missed``, ``sequence``, ``safety``,
        ``lead_in``.

        Raises
        ------
        ShapeError, NonFiniteError, PeriodError, LimitError
            As ``limits.check(commands, dt, from_rest=True)``, before anything is sent;
            ``LimitError`` too for an approach refused.
        ControllerError
            No controller, a controller that fell silent for ``timeout`` or stopped the motion,
            or a safety stop; ``.run`` holds the rows so far.
        """
        approach = self.approach if approach is None else approach
        if not isinstance(approach, bool):
            raise TypeError(f"approach: expected True or False, got {approach!r}")
        u = self.limits.check(commands, self.dt, name="commands", owner="robot.dt", from_rest=True)
        nominal = u if self.safety.max_deviation is not None else None
        job = _loop.Job(approach, u, nominal, self.hold_cycles)
        if feedforward is not None:
            job.source, job.planned, job.forces, job.commands = self._online(feedforward, u, forces)
        if not self.connected:
            self.connect()
        conn, process, shared = self._conn, self._process, self._shared  # close() from another thread may clear them
        assert conn is not None and process is not None and shared is not None
        self._lead_in(np.array(shared.held), job)  # a refused approach is refused before anything is sent
        self._jobs += 1
        job.ident = self._jobs
        job.share()
        try:
            conn.send(("job", job))
            try:
                answer = self._answer(conn, process, job.ident)
            except KeyboardInterrupt:
                conn.send(("abort",))  # the loop brakes to rest; its answer is read here, not by the next execute
                self._answer(conn, process, job.ident)
                raise
            run = self._run(job.result(answer))
        except (OSError, EOFError):
            raise ControllerError(f"{type(self).__name__}: closed during execute") from None
        finally:
            job.release(unlink=True)
        if answer["error"] is not None:
            raise ControllerError(answer["error"], run=run, last=answer["last"])
        assert run is not None
        return run

    def _answer(self, conn, process, ident: int) -> dict:
        """The loop's answer to job ``ident`` (answers to earlier, abandoned jobs are dropped)."""
        while True:
            while not conn.poll(0.1):
                if not process.is_alive():
                    raise ControllerError(f"{type(self).__name__}: the cycle loop's process ended (exit code {process.exitcode})")
            message = conn.recv()
            if message[0] == "crashed":
                raise ControllerError(f"{type(self).__name__}: the cycle loop failed:\n{message[1]}")
            if message[1] == ident:
                return message[2]

    def _run(self, result: dict) -> Run | None:
        if result["rows"] == 0:
            return None
        fields = ("command", "measured", "received", "latency", "late", "missed", "sequence", "safety", "lead_in")
        return Run(dt=self.dt, **{name: result[name] for name in fields})

    def _lead_in(self, pose: np.ndarray, job) -> np.ndarray:
        """(m, n) rad sent before row 0 from rest at ``pose``: the approach to ``commands[0]`` (none
        within APPROACH_TOLERANCE), then ``hold_cycles`` times ``commands[0]``. Raises
        ``LimitError`` if an approach is needed and not allowed."""
        first = job.commands[0]
        gap = np.abs(first - pose)
        if gap.max() <= APPROACH_TOLERANCE:
            move = np.empty((0, self.n_joints))
        elif not job.approach:
            j = int(np.argmax(gap))
            raise LimitError(
                f"commands: sample 0 is {gap[j]:.6g} rad from the held pose on joint {j} (tolerance {APPROACH_TOLERANCE:g} rad) and approach=False"
            )
        else:
            move = approach_path(pose, first, self.limits, self.dt)
            log.info("%s: approach to commands[0] in %d cycles (%.3g s)", type(self).__name__, move.shape[0], move.shape[0] * self.dt)
        return np.vstack([move, np.repeat(first[None], job.hold_cycles, axis=0)])

    def _online(self, feedforward, planned: np.ndarray, forces):
        """(stream primed with the lookahead, planned, forces, proposals with command 0 in row 0)."""
        check_period("commands", planned, feedforward.command_dt_, owner="the filter's command_dt_")
        if abs(feedforward.command_dt_ - self.dt) > 1e-9 * self.dt:
            raise ValueError(f"feedforward: fitted at a command period of {feedforward.command_dt_:g} s, but this robot's dt is {self.dt:g} s")
        stream = feedforward.stream()
        f = None
        if stream.n_f:
            if forces is None:
                raise ValueError(f"forces: the feedforward has {stream.n_f} force taps and needs the predicted joint forces (N, {self.n_joints}) N m")
            f = as_signal("forces", forces, n_joints=self.n_joints)
            if f.shape != planned.shape:
                raise ShapeError(f"forces: expected shape {planned.shape} like commands, got {f.shape}")
        elif forces is not None:
            raise ValueError("forces: the feedforward has no force taps (n_f = 0), so it takes no forces")
        proposals = np.empty_like(planned)
        last = planned.shape[0] - 1
        out = None
        for i in range(stream.lookahead + 1):
            k = min(i, last)
            out = stream.step(planned[k], None if f is None else f[k])
        if out is None or not np.isfinite(out).all():
            raise ValueError(f"feedforward: its command 0 is {out} (expected {self.n_joints} finite joint positions, rad)")
        proposals[0] = out
        for word, bound, bad in (
            ("below position_min", self.limits.position_min, out < self.limits.position_min),
            ("above position_max", self.limits.position_max, out > self.limits.position_max),
        ):
            if bad.any():
                j = int(np.argmax(bad))
                raise LimitError(f"feedforward: its command 0 on joint {j} is {out[j]:.6g} rad, {word} {bound[j]:.6g} rad")
        return stream, planned, f, proposals


def _within_wire(limits: JointLimits, quantum: float, dt: float) -> JointLimits:
    """``limits`` narrowed by what a rounding of ``quantum`` rad on each value can add."""
    if quantum == 0.0:
        return limits
    speed, acceleration = limits.speed - 2 * quantum / dt, limits.acceleration - 4 * quantum / dt**2
    for name, narrowed, room, unit in (("speed", speed, 2 * quantum / dt, "rad/s"), ("acceleration", acceleration, 4 * quantum / dt**2, "rad/s²")):
        if np.any(narrowed <= 0):
            given = ", ".join(f"{x:.6g}" for x in getattr(limits, name))
            raise ValueError(
                f"limits: expected {name} limits above {room:.6g} {unit}, what the wire's rounding of {quantum:.3g} rad can add in one cycle of {dt:g} s, got [{given}] {unit}"
            )
    return JointLimits(limits.position_min + quantum, limits.position_max - quantum, speed, acceleration)


def _joint_vector(name: str, value, n: int) -> np.ndarray:
    out = as_vector(name, value, size=n, item="joint")
    out.setflags(write=False)
    return out
