"""``pathlearn fit``: the feedforward filter of eq. (4) from paths and the commands learned for them."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ..io import FORMATS
from ._common import as_flags, command_file, in_file_terms, joint_path, note, npz_output, reading, robot, same_period

EPILOG = """\
Give pairs PATH LEARNED: a path (joint `time, q_1..q_n` in rad, or degrees with --degrees; or
Cartesian `time, x, y, z[, qw, qx, qy, qz]` with --robot for its kinematics), resampled to the
model's command period, and what was learned for it: the .npz of `pathlearn learn` (its best
commands; it must have learned this path), or a command file `time, command_1..command_n` (rad,
or degrees with --degrees) at that period, of as many rows. With --robot the paths are checked
against its limits. Writes pl.Feedforward(n_w=...).fit(paths, learned, model=...) with
Feedforward.save. Commands learned from a sensor (`pathlearn learn --sensor-log`) carry the gears'
static deflection: the filter then gets its static term (Feedforward(static="auto")), which needs
the robot file's kinematics (--robot).

example:
  pathlearn fit path.csv learned.npz --model model.npz --robot robot.toml -o ff.npz
"""

#: rad: a LearnResult learned the path read when its first commands (the path itself) are this close to it.
SAME_PATH = 1e-9


def run(args) -> int:
    from .._validation import as_count, as_positive

    out = npz_output("-o", args.output, args.force)
    if len(args.pairs) % 2:
        raise ValueError(f"expected pairs PATH LEARNED, got {len(args.pairs)} file name{'' if len(args.pairs) == 1 else 's'}")
    n_w = as_count("--n-w", args.n_w, minimum=1)
    prior_std = as_positive("--prior-std", args.prior_std)
    import pathlearn as pl

    with reading("--model"):
        model = pl.JointModels.load(args.model)
    dt = model.command_dt
    bot = None if args.robot is None else robot(args.robot)
    if bot is not None:
        same_period(f"--model: {args.model}", "identified from commands", dt, "the robot's period", bot.dt, source=args.robot)
    paths, learned = [], []
    for path_name, learned_name in zip(args.pairs[::2], args.pairs[1::2]):
        q, path = joint_path("path", path_name, dt, bot=bot, degrees=args.degrees, robot_file=args.robot)
        commands = _learned_commands(learned_name, q, path_name, path.start_time, dt, args)
        paths.append(q)
        learned.append(commands)
    try:
        sensed = any(isinstance(x, pl.LearnResult) and x.sensed for x in learned)
        kinematics = getattr(bot, "kinematics", None) if sensed else None
        if sensed and kinematics is None:
            raise ValueError("--robot: the commands were learned from a sensor, so the filter gets a static term, which needs the robot file's kinematics")
        ff = pl.Feedforward(n_w=n_w, prior_std=prior_std).fit(paths, learned, model=model, kinematics=kinematics)
    except ValueError as exc:
        raise as_flags(exc, {"n_w": "--n-w", "prior_std": "--prior-std", "kinematics": "--robot"}) from None
    written = ff.save(out)
    static = "" if ff.static_ == "none" else " and a static term (gravity through the gears: learned from a sensor)"
    print(f"fitted {ff.r_.shape[0]} joints, {ff.r_.shape[1]} taps each{static}, on {len(paths)} path{'' if len(paths) == 1 else 's'}; wrote {written}")
    return 0


def _learned_commands(name: str, q, path_name: str, start: float, dt: float, args):
    """What was learned for the path ``q`` (of file ``path_name``, first time ``start``) at
    ``dt`` s: a LearnResult file's result (its first run must be ``q``), or a command table's
    commands."""
    import pathlearn as pl

    if Path(name).suffix.lower() in FORMATS:
        commands, _ = command_file("learned", name, dt, owner="the model's command period", source=args.model, degrees=args.degrees)
        learned_for = None  # a table does not say which path it was learned for
    else:  # a LearnResult: name.npz, or name itself
        with reading("learned"):
            result = pl.LearnResult.load(name)
        same_period(name, "learned with commands", result.best_run.dt, "the model's command period", dt, source=args.model)
        if result.stop_reason.startswith("stopped:"):
            print(f"pathlearn: warning: {name}: learning was {note(result.stop_reason, dt=dt, start=start)}; fitting to its best run so far", file=sys.stderr)
        commands, learned_for = result.commands, np.asarray(result.runs[0].command)
    if commands.shape != q.shape:
        raise ValueError(f"{name}: {commands.shape} commands (rows, joints), expected {q.shape} like {path_name} at {dt * 1e3:g} ms")
    if learned_for is None:
        return commands
    _same_path(name, learned_for, path_name, np.asarray(q), start, dt, args.degrees)
    return result


def _same_path(name: str, learned_for, path_name: str, q, start: float, dt: float, degrees: bool) -> None:
    """Refuse a LearnResult ``name`` that learned another path than ``q`` (of ``path_name``): its
    first run's commands are the path it learned."""
    difference = np.abs(learned_for - q)
    if difference.max() <= SAME_PATH:
        return
    k, j = (int(i) for i in np.unravel_index(np.argmax(difference), difference.shape))
    text = in_file_terms(
        f"{name}: learned another path than {path_name}: the path it learned (its first run's commands) differs from it by up to "
        f"{difference[k, j]:.3g} rad (sample {k}, joint {j}); give each path with what was learned for it",
        dt=dt,
        start=start,
    )
    if not degrees and np.abs(learned_for - np.radians(q)).max() <= 1e-6:
        text += f"; in degrees {path_name} would be that path: if it is in degrees, use --degrees"
    raise ValueError(text)


def add(sub, formatter) -> None:
    p = sub.add_parser("fit", help="fit the feedforward filter of eq. (4) to paths and their learned commands", formatter_class=formatter, epilog=EPILOG)
    p.add_argument(
        "pairs",
        nargs="+",
        metavar="PATH LEARNED",
        help="a path file and what was learned for it (.npz of pathlearn learn, or a command file); more pairs may follow",
    )
    p.add_argument("--model", required=True, help="the identified model (JointModels.save, .npz)")
    p.add_argument("--robot", default=None, help="the robot description (TOML), for Cartesian paths, the limits and a check of the period")
    p.add_argument("--n-w", type=int, default=7, help="taps of the filter per joint (default 7)")
    p.add_argument("--prior-std", type=float, default=1.0, help="prior standard deviation of the coefficients (default 1.0)")
    p.add_argument("-o", "--output", required=True, help="the filter file to write (.npz appended if missing)")
    p.add_argument("--degrees", action="store_true", help="the angles of the joint paths and command files are in degrees (a learn .npz is in rad)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.set_defaults(run=run)
