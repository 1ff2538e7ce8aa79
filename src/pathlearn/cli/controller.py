"""``pathlearn controller``: a simulated KUKA RSI or ABB EGM controller over UDP, for testing an adapter."""

from __future__ import annotations

import socket
import sys
import time

import numpy as np

CONTROLLER_EPILOG = """\
The controller plays the robot's side: it sends a packet to the PC every cycle, waits for the
reply and steps the simulated Manutec r3 with the new set point (RSI: start pose + AK in
absolute mode, sensor type ImFree; EGM: planned.joints). Until the first reply it re-sends its
first packet, so the adapter may start afterwards. It stops the motion like a real controller
(RSI: 100 late replies or a correction beyond the joint ranges; EGM: 1 s without a reply; both:
a set point beyond the robot's limits) and then exits 1 with the reason; Ctrl-C exits 0.

example:
  pathlearn controller rsi --port 49152 --dt 0.004 --realtime
"""


def _controller_settings(args) -> tuple[float, int]:
    """The controller verb's --dt (s, a whole number of ms) and --port, checked (ValueError names the flag)."""
    dt_ms = args.dt * 1e3
    if not np.isfinite(dt_ms) or dt_ms < 0.5 or abs(dt_ms - round(dt_ms)) > 1e-6:
        raise ValueError(f"--dt: expected a whole number of milliseconds (e.g. 0.004 for 4 ms), got {args.dt:g} s")
    if not 1 <= args.port <= 65535:
        raise ValueError(f"--port: expected a UDP port 1..65535, got {args.port}")
    if args.cycles is not None and args.cycles < 1:
        raise ValueError(f"--cycles: expected a number of cycles >= 1, got {args.cycles}")
    try:
        socket.gethostbyname(args.host)
    except OSError as exc:
        raise ValueError(f"--host: cannot resolve {args.host!r} to an IPv4 address ({exc})") from None
    return round(dt_ms) / 1e3, args.port


def _status_line(elapsed: float, status) -> str:
    state = {"waiting": "waiting for the PC's first reply", "running": "running", "stopped": "stopped"}[status.state]
    if status.mci_state is not None:
        state += f" (MCI {status.mci_state})"
    return f"{elapsed:7.1f} s  cycles {status.cycles:8d}  late {status.late:6d}  malformed {status.malformed:6d}  {state}"


def run(args) -> int:
    from ._common import robot_terms

    dt, port = _controller_settings(args)
    from ..robots.testing import EgmController, RsiController
    from ..sim import ManutecR3

    robot = ManutecR3(dt=dt, seed=args.seed)
    kind = RsiController if args.protocol == "rsi" else EgmController
    ctrl = kind(robot, port, host=args.host, realtime=args.realtime)
    clock = "realtime" if args.realtime else "lockstep (each packet as soon as the PC answered)"
    reason, code = "", 0
    with ctrl:
        started = time.perf_counter()  # the status lines count from the controller's start
        host, own_port = ctrl.address
        print(f"{args.protocol.upper()} controller at {host}:{own_port} sending to {args.host}:{port} every {dt * 1e3:g} ms, {clock}; Ctrl-C stops", flush=True)
        next_line = started
        try:
            while True:
                status = ctrl.status()
                now = time.perf_counter()
                if now >= next_line:
                    print(_status_line(now - started, status), flush=True)
                    next_line += 1.0
                if not status.running:
                    reason, code = f"the controller stopped: {robot_terms(str(status.stopped_reason))}", 1
                    break
                if args.cycles is not None and status.cycles >= args.cycles:
                    reason = f"stopped after {status.cycles} cycles (--cycles {args.cycles})"
                    break
                time.sleep(0.02)
        except KeyboardInterrupt:
            reason = "stopped by Ctrl-C"
    print(_status_line(time.perf_counter() - started, ctrl.status()))
    print(reason, file=sys.stderr if code else sys.stdout)
    return code


def add(sub, formatter) -> None:
    controller = sub.add_parser(
        "controller",
        help="run a simulated KUKA RSI or ABB EGM controller (the robot's side, over UDP) for testing an adapter",
        formatter_class=formatter,
        epilog=CONTROLLER_EPILOG,
    )
    controller.add_argument("protocol", choices=["rsi", "egm"], help="rsi: KUKA RSI (XML); egm: ABB EGM (protobuf)")
    controller.add_argument("--port", type=int, required=True, help="the PC's UDP port the controller sends to")
    controller.add_argument("--host", default="127.0.0.1", help="the PC's address (default 127.0.0.1)")
    controller.add_argument("--dt", type=float, default=0.004, help="cycle time, s, a whole number of ms (default 0.004)")
    controller.add_argument(
        "--realtime", action="store_true", help="one cycle per dt on the wall clock (default: lockstep, the next packet as soon as the PC answered)"
    )
    controller.add_argument(
        "--seed", type=int, default=0, help="the simulated robot's seed, ManutecR3(seed=S) (default 0; it seeds the measurement noise, which is 0 by default)"
    )
    controller.add_argument("--cycles", type=int, default=None, help="stop after this many cycles, exit 0 (default: run until Ctrl-C)")
    controller.set_defaults(run=run)
