"""``pathlearn excitation``: the training motion for identification, as commands to run on the robot."""

from __future__ import annotations

from ._common import in_file_terms, robot, table_output

EPILOG = """\
Writes pl.training_motion(robot, ...) as `time, command_1..command_n` (rad; --degrees for degrees),
CSV or Parquet by the suffix, checked against the robot file's limits. Run it on the robot, record
a log (`time, command_i, measured_i`) and give the log to `pathlearn identify`.

example:
  pathlearn excitation --robot robot.toml -o motion.csv --period 0.016
"""

#: pl.training_motion's arguments as the command line calls them.
FLAGS = {"period": "--period", "n_samples": "--samples", "seed": "--seed"}
#: pl.training_motion's names of the robot's attributes as the robot file's keys.
ROBOT_KEYS = {"robot.limits": "[limits]", "robot.resolution": "[robot].resolution", "q0": "[robot].home"}


def run(args) -> int:
    out = table_output("-o", args.output, args.force)
    import pathlearn as pl

    bot = robot(args.robot)
    try:
        u = pl.training_motion(bot, n_samples=args.samples, period=args.period, seed=args.seed)
    except ValueError as exc:  # told with the flag, else it is about the robot of the file (robot.limits: its [limits])
        name, _, rest = str(exc).partition(": ")
        if name in FLAGS:
            text = f"{FLAGS[name]}: {rest.replace('multiple of dt = ', 'multiple of the robot period ')}"
        else:
            text = f"--robot: {args.robot}: {ROBOT_KEYS[name]}: {rest}" if name in ROBOT_KEYS else f"--robot: {args.robot}: {exc}"
        raise type(exc)(in_file_terms(text)) from None
    written = pl.io.write_commands(out, u, bot.dt, degrees=args.degrees, limits=bot.limits, overwrite=args.force)
    print(f"wrote {written}: {u.shape[0]} commands of {u.shape[1]} joints every {bot.dt * 1e3:g} ms ({(u.shape[0] - 1) * bot.dt:g} s)")
    return 0


def add(sub, formatter) -> None:
    p = sub.add_parser(
        "excitation", help="write the training motion for identification (commands to run on the robot)", formatter_class=formatter, epilog=EPILOG
    )
    p.add_argument("--robot", required=True, help="the robot description (TOML)")
    p.add_argument("-o", "--output", required=True, help="the command file to write (.csv, .parquet or .pq)")
    p.add_argument("--period", type=float, default=None, help="the model's period, s, a multiple of the robot's dt (default: the robot's dt)")
    p.add_argument("--samples", type=int, default=200, help="samples at --period (default 200)")
    p.add_argument("--seed", type=int, default=0, help="seed of the excitation (default 0)")
    p.add_argument("--degrees", action="store_true", help="write the commands in degrees (default rad)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.set_defaults(run=run)
