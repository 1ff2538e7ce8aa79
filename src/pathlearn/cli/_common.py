"""What the verbs share: checks of output names before any work."""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def writable(flag: str, folder: Path) -> None:
    """Raise ValueError naming ``flag`` unless ``folder`` is, or can be made, a folder we can write into."""
    existing = folder
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ValueError(f"{flag}: {existing} is a file, not a folder" + (f", so {folder} cannot be made" if existing != folder else ""))
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        raise ValueError(f"{flag}: cannot write into {existing}: {exc.strerror}") from None


def table_output(flag: str, path: str, force: bool) -> Path:
    """``path`` checked for writing a CSV or Parquet table before any work (ValueError naming ``flag``)."""
    from ..io import check_output

    try:
        return check_output(path, overwrite=force)
    except FileExistsError:
        raise ValueError(f"{flag}: {path} exists; use --force to overwrite it") from None
    except (ValueError, OSError) as exc:
        raise ValueError(f"{flag}: {_without_name(exc)}") from None


def npz_output(flag: str, path: str, force: bool) -> Path:
    """The ``.npz`` file a model or filter will be written to (``.npz`` appended if missing), checked before any work."""
    from .._npzfile import npz_path

    out = npz_path(path)
    if out.is_dir():
        raise ValueError(f"{flag}: {out} is a folder, expected a file name")
    if not out.parent.is_dir():
        if out.parent.exists():
            raise ValueError(f"{flag}: {out.parent} is a file, not a folder, so {out} cannot be written")
        raise ValueError(f"{flag}: the folder {out.parent} of {out} does not exist")
    if out.exists() and not force:
        raise ValueError(f"{flag}: {out} exists; use --force to overwrite it")
    writable(flag, out.parent)
    return out


def _without_name(exc: Exception) -> str:
    """The message of an io check without its leading ``path: `` (the flag names it instead)."""
    text = str(exc)
    return text[len("path: ") :] if text.startswith("path: ") else text


def columns(spec: str | None) -> dict | None:
    """``--columns SPEC`` as io's ``columns=`` mapping (None without the flag)."""
    from ..io import parse_columns

    if spec is None:
        return None
    try:
        return parse_columns(spec)
    except ValueError as exc:
        raise ValueError(f"--{exc}" if str(exc).startswith("columns: ") else f"--columns: {exc}") from None


@contextmanager
def named(flag: str) -> Iterator[None]:
    """A missing input file is reported under ``flag`` (the argument that named it)."""
    try:
        yield
    except FileNotFoundError as exc:
        raise FileNotFoundError(f"{flag}: {_without_name(exc)}") from None


def robot(path: str):
    """The robot described by the TOML file ``path`` (``--robot``)."""
    from ..io import load_robot

    with named("--robot"):
        return load_robot(path)


def command_file(name: str, dt: float, *, owner: str, source: str | None = None, degrees: bool = False, flag: str = "commands"):
    """The command file ``name`` (``time, command_1..command_n``) as pl.io.read_path reads it at
    ``dt`` s (a PathFile): a file at another period is refused, naming ``owner`` (whose period
    ``dt`` is, e.g. "the robot's period", and the file it comes from, ``source``), since commands
    are sent as they are. A missing file is
    reported under ``flag``; a file without ``command_1`` says what a command file is."""
    import pathlearn as pl

    from ..errors import FormatError
    from ..io._tables import Table

    with named(flag):
        try:
            commands = pl.io.read_path(name, dt=dt, kind="joint", degrees=degrees, columns={"q": "command_{}"})
        except FormatError as exc:
            if "no column 'command_1'" not in str(exc):
                raise
            header = Table(name).header
            shown = ", ".join(map(repr, header[:12])) + (", ..." if len(header) > 12 else "")
            what = "a command file has time, command_1 .. command_n (as excitation, apply and learn --commands write them)"
            raise FormatError(f"{name}: no column 'command_1'; {what}, its columns are {shown}") from None
    if commands.resampled_from is not None:
        where = "" if source is None else f" ({source})"
        raise ValueError(
            f"{name}: commands every {commands.source_dt * 1e3:g} ms, {owner} is {dt * 1e3:g} ms{where}; commands are sent as they are, one row per cycle, not resampled"
        )
    return commands


def within_limits(bot, q, *, file: str, what: str, column: str | None = None, start: float = 0.0, degrees: bool = False, then: str = ""):
    """``q`` (read from ``file``) checked against the robot's limits, from rest where the robot
    starts from rest; returns it as an array. A violation is a LimitError (exit 2) told in the
    file's terms: the time in the file and the ``column`` (e.g. ``"q_{}"``; else the joint, from
    1), with a hint when the angles are within the position limits in degrees; ``then`` is added
    at its end (e.g. ``"; nothing was sent"``)."""
    import numpy as np

    from ..errors import LimitError

    try:
        return bot.limits.check(q, bot.dt, name=f"{file}: {what}", from_rest=bool(getattr(bot, "starts_from_rest", False)))
    except LimitError as exc:
        text = str(exc)
        if exc.sample is not None and exc.joint is not None:
            where = f"column {column.format(exc.joint + 1)}" if column else f"joint {exc.joint + 1}"
            text += f" (at time {start + exc.sample * bot.dt:.6g} s in the file, {where})"
        u = np.asarray(q, dtype=float)
        lo, hi = bot.limits.position_min, bot.limits.position_max
        if not degrees and ((u < lo) | (u > hi)).any() and not ((np.radians(u) < lo) | (np.radians(u) > hi)).any():
            text += "; in degrees the file's angles would be within the position limits: if it is in degrees, use --degrees"
        raise LimitError(text + then, sample=exc.sample, joint=exc.joint) from None


def joint_path(name: str, bot, *, degrees: bool = False, robot_file: str | None = None, flag: str = "path"):
    """The joint path of file ``name`` at ``bot.dt`` (a Cartesian one through the robot's
    kinematics), checked against the robot's limits (:func:`within_limits`); its resampling note
    printed. ValueError (exit 2) for a Cartesian path without kinematics, naming ``robot_file``
    when given, or a path outside the limits, naming the file."""
    import pathlearn as pl

    with named(flag):
        path = pl.io.read_path(name, dt=bot.dt, kinematics=getattr(bot, "kinematics", None), q0=getattr(bot, "home", None), degrees=degrees)
    print(path.note)
    if path.joints is None:
        where = f"([kinematics] in {robot_file})" if robot_file else "(a robot file with kinematics, --robot)"
        raise ValueError(f"{name}: a Cartesian path needs the robot's kinematics {where}")
    column = "q_{}" if path.kind == "joint" else None
    within_limits(bot, path.joints, file=name, what="the path", column=column, start=path.start_time, degrees=degrees)
    return path.joints
