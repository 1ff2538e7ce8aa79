"""``pathlearn fit``: the feedforward filter of eq. (4) from paths and the commands learned for them."""

from __future__ import annotations

from pathlib import Path

from ..io import FORMATS
from ._common import command_file, named, npz_output, robot

EPILOG = """\
Give pairs PATH LEARNED: a path (joint `time, q_1..q_n` in rad, or Cartesian `time, x, y, z[, qw,
qx, qy, qz]` with --robot for its kinematics), resampled to the model's command period, and what
was learned for it: the .npz of `pathlearn learn` (its best commands), or a command file `time,
command_1..command_n` (rad) at that period, of as many rows. Writes
pl.Feedforward(n_w=...).fit(paths, learned, model=...) with Feedforward.save.

example:
  pathlearn fit path.csv learned.npz --model model.npz -o ff.npz
"""


def run(args) -> int:
    out = npz_output("-o", args.output, args.force)
    if len(args.pairs) % 2:
        raise ValueError(f"expected pairs PATH LEARNED, got {len(args.pairs)} file name{'' if len(args.pairs) == 1 else 's'}")
    import pathlearn as pl

    with named("--model"):
        model = pl.JointModels.load(args.model)
    dt = model.command_dt
    bot = None if args.robot is None else robot(args.robot)
    if bot is not None and abs(bot.dt - dt) > 1e-12:
        raise ValueError(f"--model: {args.model} was identified from commands every {dt * 1e3:g} ms, the robot's period is {bot.dt * 1e3:g} ms")
    paths, learned = [], []
    for path_name, learned_name in zip(args.pairs[::2], args.pairs[1::2]):
        with named("path"):
            path = pl.io.read_path(path_name, dt=dt, kinematics=getattr(bot, "kinematics", None), q0=getattr(bot, "home", None))
        print(path.note)
        if path.joints is None:
            raise ValueError(f"{path_name}: a Cartesian path needs a robot file with kinematics (--robot)")
        commands = _learned_commands(learned_name, dt)
        if commands.shape != path.joints.shape:
            raise ValueError(f"{learned_name}: {commands.shape} commands (rows, joints), expected {path.joints.shape} like {path_name} at {dt * 1e3:g} ms")
        paths.append(path.joints)
        learned.append(commands)
    ff = pl.Feedforward(n_w=args.n_w, prior_std=args.prior_std).fit(paths, learned, model=model)
    written = ff.save(out)
    print(f"fitted {ff.r_.shape[0]} joints, {ff.r_.shape[1]} taps each, on {len(paths)} path{'' if len(paths) == 1 else 's'}; wrote {written}")
    return 0


def _learned_commands(name: str, dt: float):
    """The best commands of a LearnResult file (``.npz``) or a command table, at ``dt`` s."""
    import pathlearn as pl

    if Path(name).suffix.lower() not in FORMATS:  # a LearnResult: name.npz, or name itself
        with named("learned"):
            result = pl.LearnResult.load(name)
        if abs(result.best_run.dt - dt) > 1e-12:
            raise ValueError(f"{name}: learned with commands every {result.best_run.dt * 1e3:g} ms, the model's command period is {dt * 1e3:g} ms")
        return result.commands
    return command_file(name, dt, owner="the model's command period", flag="learned").joints


def add(sub, formatter) -> None:
    p = sub.add_parser("fit", help="fit the feedforward filter of eq. (4) to paths and their learned commands", formatter_class=formatter, epilog=EPILOG)
    p.add_argument(
        "pairs",
        nargs="+",
        metavar="PATH LEARNED",
        help="a path file and what was learned for it (.npz of pathlearn learn, or a command file); more pairs may follow",
    )
    p.add_argument("--model", required=True, help="the identified model (JointModels.save, .npz)")
    p.add_argument("--robot", default=None, help="the robot description (TOML), for Cartesian paths and a check of the period")
    p.add_argument("--n-w", type=int, default=7, help="taps of the filter per joint (default 7)")
    p.add_argument("--prior-std", type=float, default=1.0, help="prior standard deviation of the coefficients (default 1.0)")
    p.add_argument("-o", "--output", required=True, help="the filter file to write (.npz appended if missing)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.set_defaults(run=run)
