"""``pathlearn apply``: commands for a new path from a fitted feedforward filter, within the robot's limits."""

from __future__ import annotations

import sys

from ._common import joint_path, note, reading, robot, same_period, table_output

EPILOG = """\
The path is a joint path (`time, q_1..q_n`, rad; --degrees for degrees) or a Cartesian one
(`time, x, y, z` in m, optional `qw, qx, qy, qz`; needs the robot file's kinematics), resampled
to the robot's period and checked against its limits. The filter's commands are brought inside
the robot's limits (pl.learning.within_limits; what was changed is printed) and written as
`time, command_1..command_n` (rad, or degrees with --degrees). Without --ff the commands are the
path itself, uncorrected (to run it on the robot for comparison).

example:
  pathlearn apply newpath.csv --ff ff.npz --robot robot.toml -o commands.csv
"""


def run(args) -> int:
    out = table_output("-o", args.output, args.force)
    import pathlearn as pl

    from ..learning import within_limits

    bot = robot(args.robot)
    ff = None
    if args.ff is not None:
        with reading("--ff"):
            ff = pl.Feedforward.load(args.ff)
        same_period(f"--ff: {args.ff}", "fitted to commands", ff.command_dt_, "the robot's period", bot.dt, source=args.robot)
    q, path = joint_path("path", args.path, bot.dt, bot=bot, degrees=args.degrees, robot_file=args.robot)  # the path itself must be feasible
    from_rest = bool(getattr(bot, "starts_from_rest", False))
    u, notes = (q, ()) if ff is None else within_limits(q, ff.apply(q), bot.limits, bot.dt, from_rest=from_rest)
    for text in notes:
        print(f"limits: {note(text, dt=bot.dt, start=path.start_time)}", file=sys.stderr)
    written = pl.io.write_commands(out, u, bot.dt, degrees=args.degrees, limits=bot.limits, overwrite=args.force)
    how = "the path itself, without a filter" if ff is None else ("brought within the limits" if notes else "within the limits as the filter gave them")
    unit = "deg" if args.degrees else "rad"
    print(f"wrote {written}: {u.shape[0]} commands every {bot.dt * 1e3:g} ms ({unit}), {how}")
    return 0


def add(sub, formatter) -> None:
    p = sub.add_parser("apply", help="commands for a new path from a fitted feedforward filter, within the limits", formatter_class=formatter, epilog=EPILOG)
    p.add_argument("path", help="the path (.csv, .parquet or .pq)")
    p.add_argument("--ff", default=None, help="the fitted filter (Feedforward.save, .npz); without it the path itself")
    p.add_argument("--robot", required=True, help="the robot description (TOML)")
    p.add_argument("-o", "--output", required=True, help="the command file to write (.csv, .parquet or .pq)")
    p.add_argument("--degrees", action="store_true", help="the joint path's angles are in degrees, and so are the commands written")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.set_defaults(run=run)
