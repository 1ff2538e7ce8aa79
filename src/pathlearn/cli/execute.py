"""``pathlearn execute``: run a command file on the robot and record the log."""

from __future__ import annotations

import contextlib
import sys
import threading
import time

import numpy as np

from ._common import bind_error, command_file, connecting, reading, save_partial, table_output, within_limits

EPILOG = """\
COMMANDS is a command file `time, command_1..command_n` (rad; --degrees for degrees) as
`pathlearn excitation`, `apply` and `learn --commands` write it, one row every robot period: a file at
another period is refused, not resampled. The commands are checked against the robot file's
limits before anything moves, then sent one row per cycle: kind = "sim" runs the simulated r3;
kind = "rsi" or "egm" binds [connection].port and waits up to 10 s for the controller's first
packet (its RSI or EGM program running and sending to this PC; the wait is said on stderr),
moves to the first row and holds there briefly, then runs the rows.

The log -o holds `time, command_i, measured_i` (rad, or degrees with --degrees, like the
commands) and what the robot records besides (the sim: true_i; a controller: received,
latency, late, missed, sequence); `pathlearn identify` and `pathlearn evaluate` read it (with
--degrees too). An existing -o is not replaced without --force. The summary printed is how the
robot tracked its commands, |command - measured|: for corrected commands that is not the path's
error, which `pathlearn evaluate` gives against the path.

A failure of the robot midway (its controller stopped the motion or fell silent) exits 1 and
writes nothing to -o; the rows recorded until then go next to it as NAME.partial.SUFFIX (for
-o log.csv: log.partial.csv, or log.partial-2.csv, ... if that exists: a partial log is never
replaced, even with --force).

example:
  pathlearn execute motion.csv --robot robot.toml -o log.csv
"""


def _where(description) -> str:
    if description.kind == "sim":
        return f"{description.name} (kind = 'sim', the simulated Manutec r3)"
    protocol = "KUKA RSI" if description.kind == "rsi" else "ABB EGM"
    return f"{description.name} ({protocol} on UDP {description.host}:{description.port})"


def run(args) -> int:
    out = table_output("-o", args.output, args.force)
    import pathlearn as pl

    from ..robots.adapter import ControllerAdapter, ControllerError

    with reading("--robot"):
        description = pl.io.read_robot(args.robot)
    bot = description.build()
    u, start = command_file("commands", args.commands, bot.dt, owner="the robot's period", source=args.robot, degrees=args.degrees)
    if u.shape[1] != bot.n_joints:
        raise ValueError(f"{args.commands}: {u.shape[1]} command columns (command_1 ..), the robot of {args.robot} has {bot.n_joints} joints")
    within_limits(bot, u, file=args.commands, what="commands", column="command_{}", start=start, degrees=args.degrees, ending="; nothing was sent")
    n = u.shape[0]
    print(f"{args.commands}: {n} rows of {u.shape[1]} joints every {bot.dt * 1e3:g} ms ({(n - 1) * bot.dt:g} s) to run on {_where(description)}")
    adapter = bot if isinstance(bot, ControllerAdapter) else None
    progress = not args.no_progress
    if adapter is not None and progress:
        print(connecting(adapter), file=sys.stderr, flush=True)
    if progress:
        print(f"executing {n} rows on {description.name} ...", end="\n" if adapter else "", file=sys.stderr, flush=True)
    started = time.perf_counter()
    try:
        with (
            adapter if adapter is not None else contextlib.nullcontext(),
            _cycles_bar(adapter if progress else None),
        ):  # an adapter's port released whatever happens
            result = bot.execute(u)
    except BaseException as exc:
        if progress:
            print("failed" if adapter else " failed", file=sys.stderr, flush=True)
        if isinstance(exc, ControllerError) and exc.run is not None:
            rows = exc.run
            save_partial(out, f"the {rows.n_samples} rows recorded", lambda name: pl.io.write_log(name, rows, degrees=args.degrees))
        if isinstance(exc, OSError) and adapter:  # connect() could not bind the port
            raise bind_error(args.robot, exc) from None
        raise
    if progress:
        print(f"{'' if adapter else ' '}done in {time.perf_counter() - started:.3g} s", file=sys.stderr, flush=True)
    written = pl.io.write_log(out, result, degrees=args.degrees, overwrite=args.force)
    print(f"wrote {written}: {result.n_samples} rows ({'deg' if args.degrees else 'rad'})")
    error = 1e3 * np.abs(np.asarray(result.command) - np.asarray(result.measured))
    print("how the robot tracked its commands (the path's errors are pathlearn evaluate's, against the path):")
    print("  joint   mean |command - measured|   max |command - measured|   (mrad)")
    for j in range(result.n_joints):
        print(f"  {j + 1:5d}   {error[:, j].mean():24.4f}   {error[:, j].max():23.4f}")
    if result.late is not None and result.missed is not None:
        print(
            f"controller: {int(np.count_nonzero(result.late))} late replies, {int(np.sum(result.missed))} missed cycles, "
            f"{len(result.safety)} safety-layer actions, {result.lead_in} cycles of approach and hold before the first row"
        )
    return 0


@contextlib.contextmanager
def _cycles_bar(adapter):
    """While the body runs: a bar of the controller cycles answered (the adapter's packet count,
    polled by a thread every 0.2 s; the approach and hold before row 0 count too). Nothing
    without an adapter."""
    if adapter is None:
        yield
        return
    from tqdm import tqdm

    done = threading.Event()

    def poll() -> None:
        with tqdm(desc="controller cycles answered", unit="cycle", file=sys.stderr, leave=False) as bar:
            while not done.wait(0.2):
                bar.update(adapter.stats.packets - bar.n)

    thread = threading.Thread(target=poll, name="pathlearn-execute-progress", daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()


def add(sub, formatter) -> None:
    p = sub.add_parser("execute", help="run a command file on the robot and record the log", formatter_class=formatter, epilog=EPILOG)
    p.add_argument("commands", help="the command file (.csv, .parquet or .pq): time, command_1..command_n")
    p.add_argument("--robot", required=True, help="the robot description (TOML)")
    p.add_argument("-o", "--output", required=True, help="the log to write (.csv, .parquet or .pq)")
    p.add_argument("--degrees", action="store_true", help="the commands are in degrees, and so is the log written")
    p.add_argument("--force", action="store_true", help="overwrite an existing log")
    p.add_argument("--no-progress", action="store_true", help="do not print the progress line (nor the wait for a controller's first packet) on stderr")
    p.set_defaults(run=run)
