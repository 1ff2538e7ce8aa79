"""``pathlearn evaluate``: the paper's error criteria of a recorded run against its path, and figures."""

from __future__ import annotations

import json
from pathlib import Path

from ._common import joint_path, log_file, robot, same_period, writable

EPILOG = """\
Compares the log's measured positions with the path (resampled to the robot's period; as many
samples as the log has rows) by pl.metrics.path_errors: the joint errors and the TCP's pose, path
and trailing errors (the robot file needs kinematics; kind = "sim" has the r3's), mean and max.
The log's angles and a joint path's are in rad, or in degrees with --degrees. A log whose
measured angles lie well outside the robot's position limits (more than 0.05 rad) is refused:
the wrong robot file, or a log in degrees read without --degrees.
--out DIR also writes errors.json, projection.png (figure 2) and pose_error.png (figure 5); an
existing file there is not replaced without --force.

example:
  pathlearn evaluate log.csv --path path.csv --robot robot.toml --out evaluation
"""

#: The files ``--out`` writes.
FILES = ("errors.json", "projection.png", "pose_error.png")
#: rad: how far outside its position limits a robot's measured angle is taken as a wrong unit or robot file.
MARGIN = 0.05


def _measured_inside(log, bot, args) -> None:
    """Refuse a log measured well outside the robot's position limits (ValueError naming the log)."""
    import numpy as np

    q = np.asarray(log.measured)
    lo, hi = bot.limits.position_min - MARGIN, bot.limits.position_max + MARGIN
    outside = (q < lo) | (q > hi)
    if not outside.any():
        return
    k, j = (int(i) for i in np.argwhere(outside)[0])
    text = (
        f"{args.log}: data row {k + 1}, column measured_{j + 1} is {q[k, j]:.6g} rad, more than {MARGIN:g} rad outside the position limits "
        f"[{bot.limits.position_min[j]:.6g}, {bot.limits.position_max[j]:.6g}] rad of joint {j + 1} of {args.robot}"
    )
    if not args.degrees and not ((np.radians(q) < lo) | (np.radians(q) > hi)).any():
        text += "; in degrees the log's angles would be within them: if it is in degrees, use --degrees"
    raise ValueError(text)


def _out_folder(args) -> Path | None:
    if args.out is None:
        return None
    out = Path(args.out)
    writable("--out", out)
    existing = [name for name in FILES if (out / name).exists()]
    if existing and not args.force:
        raise ValueError(f"--out: {out} holds {', '.join(existing)}; use --force to overwrite, or another --out")
    return out


def run(args) -> int:
    out = _out_folder(args)
    import pathlearn as pl

    bot = robot(args.robot)
    kinematics = getattr(bot, "kinematics", None)
    if kinematics is None:
        raise ValueError(f"--robot: {args.robot} has no [kinematics]; the path errors need the TCP")
    log = log_file("log", args.log, degrees=args.degrees, spec=args.columns)
    same_period(args.log, "rows", log.dt, "the robot's period", bot.dt, source=args.robot)
    if log.n_joints != bot.n_joints:
        raise ValueError(f"{args.log}: {log.n_joints} joints (measured_1 ..), the robot of {args.robot} has {bot.n_joints}")
    _measured_inside(log, bot, args)
    q_des, _ = joint_path("--path", args.path, bot.dt, bot=bot, degrees=args.degrees, robot_file=args.robot)
    if q_des.shape != log.measured.shape:
        raise ValueError(f"--path: {args.path} has {q_des.shape} samples (rows, joints) at {bot.dt * 1e3:g} ms, the log {log.measured.shape}")
    errors = pl.metrics.path_errors(kinematics, q_des, log.measured)
    mean, worst = errors.table("mean"), errors.table("max")
    print(f"\nerrors of {args.log} against {args.path}:")
    print(f"  {'':<14} {'mean':>10} {'max':>10}")
    for key in mean:
        print(f"  {key:<14} {mean[key]:10.3f} {worst[key]:10.3f}")
    if out is not None:
        from ..reports import plots

        out.mkdir(parents=True, exist_ok=True)
        (out / FILES[0]).write_text(json.dumps({"log": str(args.log), "path": str(args.path), "mean": mean, "max": worst}, indent=2) + "\n")
        ax = plots.plot_projection(kinematics, q_des, {"measured": log.measured}, ax=plots.axes())
        plots.save(ax, out / FILES[1])
        ax = plots.plot_error_along_path({"measured": errors}, bot.dt, ax=plots.axes())
        plots.save(ax, out / FILES[2])
        print(f"\nwrote {', '.join(FILES)} to {out}/")
    return 0


def add(sub, formatter) -> None:
    p = sub.add_parser("evaluate", help="the paper's error criteria of a log against its path, and figures", formatter_class=formatter, epilog=EPILOG)
    p.add_argument("log", help="the log (.csv, .parquet or .pq)")
    p.add_argument("--path", required=True, help="the desired path (.csv, .parquet or .pq): joint or Cartesian")
    p.add_argument("--robot", required=True, help="the robot description (TOML), with kinematics")
    p.add_argument("--out", default=None, help="folder for errors.json and the figures (default: print only)")
    p.add_argument("--degrees", action="store_true", help="the angles of the log and of a joint path are in degrees")
    p.add_argument("--columns", default=None, metavar="SPEC", help="the log's column names, e.g. 'time=t,command=cmd_{},measured=act_{}'")
    p.add_argument("--force", action="store_true", help="overwrite the files --out writes")
    p.set_defaults(run=run)
