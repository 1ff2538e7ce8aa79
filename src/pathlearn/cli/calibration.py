"""``pathlearn calibration``: the motion of a static calibration (rests at poses), as commands to run on the robot."""

from __future__ import annotations

import math
import sys

from ..sensing.static import MIN_REST_SAMPLES, SETTLE
from ._common import as_flags, reading, robot, table_output

EPILOG = """\
Writes pl.sensing.calibration_motion(robot, poses, dwell=..., speed_fraction=...) as `time,
command_1..command_n` (rad; --degrees for degrees), CSV or Parquet by the suffix, checked against
the robot file's limits: the robot rests --dwell s at each pose, moving between them in straight
lines in joint space within --speed-fraction of its speed and acceleration limits. Run it on the
robot while an external TCP sensor (a laser tracker) records, then give the run's log and the
sensor's log to `pathlearn fit --calibration-log LOG --calibration-sensor-log TCPLOG`: at each rest
the encoders' TCP and the sensor's differ by the gears' deflection under gravity, which the
filter's static term then knows over the poses.

--poses FILE gives the poses, one per row in columns q_1..q_n (rad, or degrees with --degrees),
visited in that order from the first. Without it, --random N (default 80) poses are drawn by
pl.sensing.calibration_poses (--seed, --spread: the share of each joint's half range around the
robot's home). Random poses are for a free workspace or the simulator: in a real cell give poses
of your own, free of obstacles on the way between them and with the sensor in sight at each.

example:
  pathlearn calibration --robot robot.toml --poses poses.csv -o calibration.csv
"""

#: The library's arguments as the command line calls them.
FLAGS = {"dwell": "--dwell", "speed_fraction": "--speed-fraction", "n_poses": "--random", "spread": "--spread", "seed": "--seed"}
#: What a pose file is, told instead of the library's hint (which names its ``columns=``).
POSES_HINT = "; a pose file has one pose per row in columns q_1 .. q_n (rad, or degrees with --degrees)"
DEFAULT_POSES = 80


def run(args) -> int:
    out = table_output("-o", args.output, args.force)
    from .._validation import as_count, as_seed

    if args.poses is not None:
        for flag, value in (("--random", args.random), ("--seed", args.seed), ("--spread", args.spread)):
            if value is not None:
                raise ValueError(f"{flag}: applies to random poses, but --poses gives the poses; give one of them")
    n_poses = as_count("--random", DEFAULT_POSES if args.random is None else args.random, minimum=1)
    seed = as_seed("--seed", 0 if args.seed is None else args.seed)
    import pathlearn as pl

    from ..robots.adapter import ControllerAdapter

    bot = robot(args.robot)
    _check_dwell(args.dwell, bot.dt)
    try:
        if args.poses is not None:
            poses = _poses(args.poses, bot, degrees=args.degrees, robot_file=args.robot)
            where = f"the {len(poses)} poses of {args.poses}"
        else:
            spread = 0.5 if args.spread is None else args.spread
            poses = pl.sensing.calibration_poses(bot, n_poses, spread=spread, seed=seed)
            where = f"{n_poses} random poses (--seed {seed}, --spread {spread:g})"
        u = pl.sensing.calibration_motion(bot, poses, dwell=args.dwell, speed_fraction=args.speed_fraction)
    except ValueError as exc:
        if isinstance(exc, pl.FormatError) or str(exc).startswith(f"{args.poses}: "):
            raise
        source = {"poses": "--poses" if args.poses is not None else "--random"}
        raise as_flags(exc, {**FLAGS, **source}, otherwise=f"--robot: {args.robot}") from None
    if args.poses is None and isinstance(bot, ControllerAdapter):
        print(
            f"pathlearn: warning: {args.robot} is a real controller: random poses may hit the cell or leave the sensor's sight; give your own with --poses",
            file=sys.stderr,
        )
    written = pl.io.write_commands(out, u, bot.dt, degrees=args.degrees, limits=bot.limits, overwrite=args.force)
    print(
        f"wrote {written}: rests of {args.dwell:g} s at {where}, {u.shape[0]} commands of {u.shape[1]} joints "
        f"every {bot.dt * 1e3:g} ms ({(u.shape[0] - 1) * bot.dt:g} s)"
    )
    return 0


def _check_dwell(dwell: float, dt: float) -> None:
    """Refuse rests too short for ``pathlearn fit``: it averages each rest from :data:`SETTLE` s
    after the command stopped, and needs :data:`MIN_REST_SAMPLES` rows of it."""
    from .._validation import as_positive

    dwell = as_positive("--dwell", dwell)
    needed = (math.ceil(SETTLE / dt - 1e-9) + MIN_REST_SAMPLES) * dt
    if round(dwell / dt) * dt < needed - 1e-9 * dt:
        raise ValueError(
            f"--dwell: rests of {dwell:g} s are too short for pathlearn fit, which averages each rest from {SETTLE:g} s after the robot stopped "
            f"over at least {MIN_REST_SAMPLES} rows of {dt * 1e3:g} ms; expected at least {needed:g} s"
        )


def _poses(name: str, bot, *, degrees: bool, robot_file: str):
    """The poses of the file ``name`` (``--poses``) in rad, within the limits of the robot ``bot``
    (of ``robot_file``); its errors in the command line's terms."""
    import numpy as np

    import pathlearn as pl

    from ..io.poses import HINT

    with reading("--poses"):
        try:
            return pl.io.read_poses(name, degrees=degrees, limits=bot.limits)
        except pl.FormatError as exc:
            raise pl.FormatError(str(exc).replace(HINT, POSES_HINT)) from None
        except pl.ShapeError as exc:
            raise pl.ShapeError(str(exc).replace("one per joint of the limits", f"one per joint of the robot ({robot_file})")) from None
        except pl.LimitError as exc:
            text = str(exc)
            if not degrees:
                q = pl.io.read_poses(name)
                lo, hi = bot.limits.position_min, bot.limits.position_max
                radians_unlikely = np.abs(q).max() > 2.0 * np.pi  # a file in rad holds no angle beyond a turn
                if radians_unlikely and not ((np.radians(q) < lo) | (np.radians(q) > hi)).any():
                    text += "; in degrees the file's angles would be within the position limits: if it is in degrees, use --degrees"
            raise pl.LimitError(text, sample=exc.sample, joint=exc.joint) from None


def add(sub, formatter) -> None:
    p = sub.add_parser(
        "calibration",
        help="write the motion of a static calibration (rests at poses, for an external sensor) as commands",
        formatter_class=formatter,
        epilog=EPILOG,
    )
    p.add_argument("--robot", required=True, help="the robot description (TOML)")
    p.add_argument("-o", "--output", required=True, help="the command file to write (.csv, .parquet or .pq)")
    p.add_argument("--poses", default=None, metavar="FILE", help="the poses to rest at, one per row: q_1..q_n (.csv, .parquet or .pq)")
    p.add_argument("--random", type=int, default=None, metavar="N", help=f"without --poses: N random poses around home (default {DEFAULT_POSES})")
    p.add_argument("--seed", type=int, default=None, help="seed of the random poses (default 0)")
    p.add_argument("--spread", type=float, default=None, help="share of each joint's half range the random poses spread over, in (0, 1] (default 0.5)")
    p.add_argument("--dwell", type=float, default=0.6, help="seconds of rest at each pose (default 0.6)")
    p.add_argument("--speed-fraction", type=float, default=0.5, help="share of the speed and acceleration limits for the moves, in (0, 1] (default 0.5)")
    p.add_argument("--degrees", action="store_true", help="the poses file and the commands written are in degrees (default rad)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.set_defaults(run=run)
