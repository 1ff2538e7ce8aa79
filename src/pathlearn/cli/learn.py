"""``pathlearn learn``: learn the commands for a path on the robot (eqs. 2-3), iteratively."""

from __future__ import annotations

import contextlib
import sys

from ._common import as_flags, bind_error, connecting, joint_path, note, npz_output, reading, robot, same_period, save_partial, table_output

EPILOG = """\
Runs pl.learn_path(robot, path, model, ...) on the robot of the file (kind = "sim": the simulated
r3; "rsi" or "egm": its controller, which must be running its program and sending to this PC; the
first packet is awaited up to 10 s) and writes the whole result with LearnResult.save: every run,
the history and the best commands, the LEARNED file `pathlearn fit` takes. The path is a joint
path (`time, q_1..q_n`, rad; --degrees for degrees) or a Cartesian one (`time, x, y, z[, qw, qx,
qy, qz]`, through the robot file's kinematics). --commands also writes the best commands as
`time, command_1..command_n` for a controller that replays files, --log that run's log (`time,
command_i, measured_i`), both in rad or, with --degrees, in degrees (the -o file is in rad).

--sensor-log 'tracker/run{run}.csv' learns the error an external sensor (a laser tracker) saw
instead of the encoders': after each run it waits (--sensor-wait, default 600 s) for that run's
log (`time, x, y, z[, qw, qx, qy, qz]`, the sensor's own clock and time stamps, m or with
--sensor-unit mm; {run} counts the runs from 0), aligns it to the run's clock and learns from it
(pl.learn_path(..., sensor=pl.io.TcpLog(...))). The robot file needs [kinematics].

A failure of the robot (its controller stopped, fell silent) exits 1 and writes nothing to -o;
the runs done until then go next to it as NAME.partial.npz (for -o learned.npz:
learned.partial.npz, or learned.partial-2.npz, ... if that exists: never replaced).

example:
  pathlearn learn path.csv --robot robot.toml --model model.npz -o learned.npz --iterations 10
"""

#: pl.learn_path's arguments as the command line calls them.
FLAGS = {
    "iterations": "--iterations",
    "max_deviation": "--max-deviation",
    "pattern": "--sensor-log",
    "measurement": "--sensor-log",
    "wait": "--sensor-wait",
    "kinematics": "--robot",
}


def run(args) -> int:
    from .._validation import as_positive

    out = npz_output("-o", args.output, args.force)
    tables = {option: table_output(option, name, args.force) for option, name in (("--commands", args.commands), ("--log", args.log)) if name is not None}
    if len(tables) == 2 and tables["--commands"].resolve() == tables["--log"].resolve():
        raise ValueError("--log: the same file as --commands")
    if args.iterations < 1:
        raise ValueError(f"--iterations: expected a number >= 1, got {args.iterations}")
    as_positive("--max-deviation", args.max_deviation)
    import pathlearn as pl

    from ..robots.adapter import ControllerAdapter

    bot = robot(args.robot)
    with reading("--model"):
        model = pl.JointModels.load(args.model)
    same_period(f"--model: {args.model}", "identified from commands", model.command_dt, "the robot's period", bot.dt, source=args.robot)
    q_des, path = joint_path("path", args.path, bot.dt, bot=bot, degrees=args.degrees, robot_file=args.robot)
    sensor = None
    if args.sensor_log is not None:
        if getattr(bot, "kinematics", None) is None:
            raise ValueError(f"--sensor-log: learning from a sensor needs the robot's kinematics: {args.robot} has no [kinematics]")
        try:
            sensor = pl.io.TcpLog(
                args.sensor_log,
                unit=args.sensor_unit,
                wait=args.sensor_wait,
                on_wait=None if args.no_progress else lambda text: print(text, file=sys.stderr, flush=True),
            )
        except ValueError as exc:
            raise as_flags(exc, FLAGS) from None
    adapter = isinstance(bot, ControllerAdapter)
    if adapter and not args.no_progress:
        print(connecting(bot), file=sys.stderr, flush=True)
    try:
        with bot if adapter else contextlib.nullcontext():  # with an adapter: its port released whatever happens
            result = pl.learn_path(
                bot, q_des, model, iterations=args.iterations, max_deviation=args.max_deviation, sensor=sensor, progress=not args.no_progress
            )
    except (Exception, KeyboardInterrupt) as exc:
        partial = getattr(exc, "learned", None)
        if partial is not None:  # the runs so far are kept beside -o; main reports the failure
            save_partial(out, f"the {len(partial.runs)} runs done", partial.save)
        if isinstance(exc, OSError) and adapter and partial is None:
            raise bind_error(args.robot, exc) from None
        if isinstance(exc, ValueError):
            raise as_flags(exc, {**FLAGS, "q_des": f"{args.path}: the path"}) from None
        raise
    for it in result.history:
        mark = "*" if it.index == result.best_iteration else ("accepted" if it.accepted else "")
        sensed = ""
        if it.encoder_cartesian is not None:
            sensed = f"  sensed pose error {1e3 * it.cartesian.pose_mean:8.4f} mm (encoders {1e3 * it.encoder_cartesian.pose_mean:8.4f} mm)"
        print(f"  run {it.index:3d}  criterion {it.criterion:12.4g}  mean |e| {1e3 * float(it.joint_mean.mean()):9.4f} mrad{sensed}  {mark}")
        for text in it.limited:
            print(f"           limits: {note(text, dt=bot.dt, start=path.start_time)}")
        for text in it.actions:
            print(f"           learning: {note(text, dt=bot.dt, start=path.start_time)}")
    print(f"{note(result.stop_reason, dt=bot.dt, start=path.start_time)}; best run {result.best_iteration} of {result.n_iterations}")
    print(f"wrote {result.save(out)}")
    if "--commands" in tables:
        print(f"wrote {pl.io.write_commands(tables['--commands'], result.commands, bot.dt, degrees=args.degrees, limits=bot.limits, overwrite=args.force)}")
    if "--log" in tables:
        print(f"wrote {pl.io.write_log(tables['--log'], result.best_run, degrees=args.degrees, overwrite=args.force)}")
    return 0


def add(sub, formatter) -> None:
    p = sub.add_parser("learn", help="learn the commands for a path on the robot (eqs. 2-3)", formatter_class=formatter, epilog=EPILOG)
    p.add_argument("path", help="the path (.csv, .parquet or .pq): joint or Cartesian")
    p.add_argument("--robot", required=True, help="the robot description (TOML)")
    p.add_argument("--model", required=True, help="the identified model (JointModels.save, .npz)")
    p.add_argument("-o", "--output", required=True, help="the result to write (LearnResult.save; .npz appended if missing)")
    p.add_argument("--commands", default=None, help="also write the best commands here (.csv, .parquet or .pq)")
    p.add_argument("--log", default=None, help="also write the best run's log here (.csv, .parquet or .pq)")
    p.add_argument(
        "--iterations",
        type=int,
        default=20,
        help="largest number of executions after the first (default 20); learning stops earlier when the error stops falling (5 runs without a 1 %% drop)",
    )
    p.add_argument("--max-deviation", type=float, default=0.2, help="largest |command - path|, rad (default 0.2)")
    p.add_argument(
        "--degrees", action="store_true", help="the joint path's angles are in degrees, and so are the tables --commands and --log write (-o stays in rad)"
    )
    p.add_argument(
        "--sensor-log",
        default=None,
        metavar="PATTERN",
        help="learn from an external sensor's logs, one per run: a file name with {run} (from 0), e.g. 'tracker/run{run}.csv'",
    )
    p.add_argument("--sensor-unit", choices=("m", "mm"), default="m", help="the unit of the sensor logs' x, y, z (default m)")
    p.add_argument("--sensor-wait", type=float, default=600.0, help="seconds to wait for each run's sensor log to appear (default 600)")
    p.add_argument(
        "--no-progress", action="store_true", help="do not show the progress bar (nor the waits for a controller's first packet and for sensor logs)"
    )
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.set_defaults(run=run)
