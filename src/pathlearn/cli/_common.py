"""What the verbs share, so that each says the same thing the same way.

- Outputs are checked before any work: :func:`writable` (a folder), :func:`table_output` (a
  CSV or Parquet table; pyarrow present for Parquet), :func:`npz_output` (a model or filter).
- Inputs are read under the flag or argument that named them (:func:`reading`: a missing or
  unreadable file, a missing optional dependency): the robot file (:func:`robot`), a log
  (:func:`log_file`), a command file (:func:`command_file`) and a path (:func:`joint_path`,
  checked against the robot's limits by :func:`within_limits`).
- The library's messages are told in the command line's terms: joints counted from 1, sample
  numbers as times in the file (:func:`in_file_terms`, :func:`note`), its argument names as the
  flags (:func:`as_flags`); periods are compared by :func:`same_period`.
"""

from __future__ import annotations

import itertools
import re
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

#: ``--degrees`` in every verb: the joint angles of the tables it reads and writes are in degrees.
DEGREES = "--degrees"
#: What to suggest when a log lacks a column (the library's hint names its ``columns=`` argument).
COLUMNS_HINT = "; name the file's columns with --columns, e.g. --columns 'time=t,command=cmd_{},measured=act_{}'"
#: What to suggest for a log with more measured (or true) columns than command columns.
FIRST_JOINTS_HINT = "list the columns to read with --columns, e.g. --columns 'measured=measured_1|measured_2|measured_3'"


def writable(argument: str, folder: Path) -> None:
    """Raise ValueError naming ``argument`` unless ``folder`` is, or can be made, a folder we can write into."""
    existing = folder
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ValueError(f"{argument}: {existing} is a file, not a folder" + (f", so {folder} cannot be made" if existing != folder else ""))
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        raise ValueError(f"{argument}: cannot write into {existing}: {exc.strerror}") from None


def table_output(argument: str, path: str, force: bool) -> Path:
    """``path`` checked for writing a CSV or Parquet table before any work (ValueError naming
    ``argument``): its suffix, its folder (existing and writable), no file there without
    ``force``, and for Parquet that pyarrow can be imported."""
    from ..io import FORMATS, check_output
    from ..io._tables import parquet_module

    try:
        out = check_output(path, overwrite=force)
    except FileExistsError:
        raise ValueError(f"{argument}: {path} exists; use --force to overwrite it") from None
    except (ValueError, OSError) as exc:
        raise ValueError(f"{argument}: {_without_name(exc)}") from None
    writable(argument, out.parent)
    if FORMATS[out.suffix.lower()] == "parquet":
        try:
            parquet_module()
        except ImportError as exc:
            raise ValueError(f"{argument}: {exc}") from None
    return out


def npz_output(argument: str, path: str, force: bool) -> Path:
    """The ``.npz`` file a model or filter will be written to (``.npz`` appended if missing), checked before any work."""
    from .._npzfile import npz_path

    out = npz_path(path)
    if out.is_dir():
        raise ValueError(f"{argument}: {out} is a folder, expected a file name")
    if not out.parent.is_dir():
        if out.parent.exists():
            raise ValueError(f"{argument}: {out.parent} is a file, not a folder, so {out} cannot be written")
        raise ValueError(f"{argument}: the folder {out.parent} of {out} does not exist")
    if out.exists() and not force:
        raise ValueError(f"{argument}: {out} exists; use --force to overwrite it")
    writable(argument, out.parent)
    return out


def save_partial(out: Path, what: str, write: Callable[[Path], Path]) -> None:
    """Keep what a failed run recorded (``what``, e.g. "the 41 rows recorded") next to ``out``,
    under the first free name ``log.partial.csv``, ``log.partial-2.csv``, ... (never an existing
    file), by ``write(name) -> written``; say where, or why not, on stderr."""
    for i in itertools.count(1):
        name = out.with_name(f"{out.stem}.partial{'' if i == 1 else f'-{i}'}{out.suffix}")
        if not name.exists():
            break
    try:
        written = write(name)
    except (OSError, ValueError) as exc:
        print(f"pathlearn: could not write {what} before the failure: {exc}", file=sys.stderr)
        return
    print(f"pathlearn: {what} before the failure are in {written}", file=sys.stderr)


def connecting(adapter) -> str:
    """What the command line says before it connects to a controller (it may wait that long)."""
    return f"waiting up to {adapter.connect_timeout:g} s for the controller's first packet on UDP {adapter.host}:{adapter.port}"


def bind_error(robot_file: str, exc: OSError) -> ValueError:
    """A controller adapter that could not bind its port: the robot file's [connection] is wrong."""
    why = str(exc.strerror or exc).removeprefix("port: ")
    return ValueError(f"--robot: {robot_file} ([connection].host, port): {why}")


def _without_name(exc: Exception) -> str:
    """The message of an io check without its leading ``path: `` (the flag names it instead)."""
    text = str(exc)
    return text[len("path: ") :] if text.startswith("path: ") else text


@contextmanager
def reading(argument: str) -> Iterator[None]:
    """Reading an input file, told under ``argument`` (the flag or argument that named it): a
    missing file, one that cannot be read (permissions), a name the reader refuses (its suffix)
    and a missing optional dependency (pyarrow, yourdfpy: the message says what to install)
    are bad input (exit 2)."""
    from ..errors import FormatError

    try:
        yield
    except FileNotFoundError as exc:
        raise FileNotFoundError(f"{argument}: {_without_name(exc)}") from None
    except OSError as exc:  # PermissionError, an I/O error: the file exists but cannot be read
        name = f" {exc.filename}" if exc.filename else ""
        raise ValueError(f"{argument}: cannot read{name}: {exc.strerror or exc}") from None
    except ImportError as exc:
        if "pip install" not in str(exc):  # not a missing optional dependency: a bug, shown as one
            raise
        raise ValueError(f"{argument}: {exc}") from None
    except ValueError as exc:
        if isinstance(exc, FormatError) or not str(exc).startswith("path: "):
            raise
        raise type(exc)(f"{argument}: {_without_name(exc)}") from None


def robot(path: str):
    """The robot described by the TOML file ``path`` (``--robot``)."""
    from ..io import load_robot

    with reading("--robot"):
        return load_robot(path)


def columns(spec: str | None, *, flag: str = "--columns") -> dict | None:
    """``--columns SPEC`` (or another ``flag``) as io's ``columns=`` mapping (None without the flag)."""
    from ..io import parse_columns

    if spec is None:
        return None
    try:
        return parse_columns(spec)
    except ValueError as exc:
        text = str(exc)
        raise ValueError(f"{flag}: {text.removeprefix('columns: ')}") from None


def log_file(argument: str, name: str, *, degrees: bool, spec: str | None, columns_flag: str = "--columns"):
    """The log ``name`` (a pl.Run) read with ``--degrees`` and ``--columns SPEC`` (the flag
    ``columns_flag``); the library's ``columns=`` in its messages told as that flag."""
    import pathlearn as pl

    from ..errors import FormatError
    from ..io.logs import HINT

    mapping = columns(spec, flag=columns_flag)
    with reading(argument):
        try:
            return pl.io.read_log(name, degrees=degrees, columns=mapping)
        except FormatError as exc:  # the library's hints name its arguments: ours are the flags
            columns_hint, first_joints_hint = (h.replace("--columns", columns_flag) for h in (COLUMNS_HINT, FIRST_JOINTS_HINT))
            text = str(exc).replace(HINT, columns_hint).replace("pass n_joints= to read the first joints only", first_joints_hint)
            if text == str(exc):
                raise
            raise FormatError(text) from None
        except (ValueError, TypeError) as exc:  # the mapping of --columns: our argument columns= is the flag
            if not str(exc).startswith("columns"):
                raise
            raise ValueError(f"{columns_flag}{str(exc).removeprefix('columns')}") from None


def same_period(subject: str, what: str, period: float, owner: str, expected: float, *, source: str | None = None, advice: str = "") -> None:
    """Refuse a ``period`` (s) other than ``expected`` (s, to 1e-9 of it): ValueError
    ``"{subject}: {what} every 4 ms, {owner} is 8 ms ({source}){advice}"``."""
    if abs(period - expected) > 1e-9 * expected:
        where = "" if source is None else f" ({source})"
        raise ValueError(f"{subject}: {what} every {period * 1e3:g} ms, {owner} is {expected * 1e3:g} ms{where}{advice}")


def as_flags(exc: ValueError, flags: dict[str, str], *, otherwise: str | None = None) -> ValueError:
    """``exc`` of the library told with the command line's flags: a message ``"n_w: ..."`` whose
    argument is a key of ``flags`` becomes ``"--n-w: ..."`` (joints counted from 1); any other
    is prefixed by ``otherwise`` (e.g. the file it is about) when given."""
    name, _, rest = str(exc).partition(": ")
    if name in flags:
        return ValueError(f"{flags[name]}: {in_file_terms(rest)}")
    text = in_file_terms(str(exc))
    return ValueError(text if otherwise is None else f"{otherwise}: {text}")


_AT_SAMPLE = re.compile(r"\bsample (\d+), (joint \d+) is\b")
_SAMPLE_SPAN = re.compile(r"\bsample (\d+) to (?:sample )?(\d+)\b")
_SAMPLES = re.compile(r"\bsamples (\d+)-(\d+)\b")
_SAMPLE = re.compile(r"\bsample (\d+)\b")
_JOINTS = re.compile(r"\bjoints? (\[[\d, ]*\]|\d+)")


def in_file_terms(text: str, *, dt: float | None = None, start: float = 0.0, column: str | None = None) -> str:
    """A library message (joints and samples counted from 0, README "Conventions") in the
    command line's terms: ``joint 2`` and ``joints [0, 2]`` counted from 1 (``joint 3``, ``joints
    1, 3``; with ``column``, e.g. ``"command_{}"``, a single joint also names its column) and,
    given the period ``dt`` (s) and the file's first time ``start`` (s), ``sample k`` as the time
    ``start + k dt`` in the file."""

    def joints(match: re.Match) -> str:
        listed = [int(j) + 1 for j in re.findall(r"\d+", match.group(1))]
        if len(listed) == 1:
            return f"joint {listed[0]}" + (f" (column {column.format(listed[0])})" if column else "")
        return "joints " + ", ".join(map(str, listed))

    def time(k: str) -> str:
        assert dt is not None
        return f"{start + int(k) * dt:.6g}"

    if dt is not None:  # "sample 3, joint 1 is 2 rad": "joint 2 at time 0.024 s is 2 rad"
        text = _AT_SAMPLE.sub(lambda m: f"{m.group(2)} at sample {m.group(1)} is", text)
    text = _JOINTS.sub(joints, text)
    if dt is None:
        return text
    text = _SAMPLE_SPAN.sub(lambda m: f"time {time(m.group(1))} s to {time(m.group(2))} s", text)
    text = _SAMPLES.sub(lambda m: f"times {time(m.group(1))}-{time(m.group(2))} s", text)
    return _SAMPLE.sub(lambda m: f"time {time(m.group(1))} s", text)


def robot_terms(text: str) -> str:
    """What a controller or the simulated robot said (a ControllerError, a stop reason) with its
    joints and axes counted from 1 (``axis 2`` of the cycle loop is ``axis 3``; ``A3`` already is)."""
    return re.sub(r"\baxis (\d+)\b", lambda m: f"axis {int(m.group(1)) + 1}", in_file_terms(text))


def note(text: str, *, dt: float, start: float = 0.0) -> str:
    """A note of pl.learning.within_limits or learn_path (``Iteration.limited``, a stop reason)
    as the command line prints it: :func:`in_file_terms`, ``max_deviation`` as its flag."""
    return in_file_terms(text, dt=dt, start=start).replace("max_deviation", "--max-deviation")


def command_file(argument: str, name: str, dt: float, *, owner: str, source: str | None = None, degrees: bool = False):
    """The command file ``name`` (``time, command_1..command_n``; degrees with ``degrees``) as a
    TimeSeries in rad at ``dt`` s, and the file's first time (s). A file at another period is
    refused, naming ``owner`` (whose period ``dt`` is, e.g. "the robot's period") and the file
    it comes from (``source``), since commands are sent as they are. Errors are told under
    ``argument``; a file without ``command_1`` says what a command file is."""
    import numpy as np

    from ..interfaces import TimeSeries
    from ..io._columns import Group
    from ..io._tables import Column, Table, joint_columns, read_timed_columns

    with reading(argument):
        table = Table(name)
        time = Column("time", "time", "time")
        what = "; a command file has time, command_1 .. command_n (as excitation, apply and learn --commands write them)"
        if "time" not in table.header:
            raise table.missing(time, what)
        wanted = joint_columns(table, Group("command", "command_{}"), None, "deg" if degrees else "rad", what)
        values, period = read_timed_columns(table, [time, *wanted], time, jitter=0.01)
    same_period(name, "commands", period, owner, dt, source=source, advice="; commands are sent as they are, one row per cycle, not resampled")
    u = np.column_stack([values[c.ours] for c in wanted])
    return TimeSeries(np.radians(u) if degrees else u, dt), float(values["time"][0])


def within_limits(bot, q, *, file: str, what: str, column: str | None = None, start: float = 0.0, degrees: bool = False, ending: str = ""):
    """``q`` (read from ``file``) checked against the robot's limits, from rest where the robot
    starts from rest; returns it as an array. A violation is a LimitError (exit 2) told in the
    file's terms (:func:`in_file_terms`: the time in the file, the joint from 1 and its
    ``column``, e.g. ``"q_{}"``), with a hint when the angles are within the position limits
    in degrees; ``ending`` is added at its end (e.g. ``"; nothing was sent"``)."""
    import numpy as np

    from ..errors import LimitError

    try:
        return bot.limits.check(q, bot.dt, name=what, from_rest=bool(getattr(bot, "starts_from_rest", False)))
    except LimitError as exc:
        text = f"{file}: {in_file_terms(str(exc), dt=bot.dt, start=start, column=column)}"
        u = np.asarray(q, dtype=float)
        lo, hi = bot.limits.position_min, bot.limits.position_max
        if not degrees and ((u < lo) | (u > hi)).any() and not ((np.radians(u) < lo) | (np.radians(u) > hi)).any():
            text += "; in degrees the file's angles would be within the position limits: if it is in degrees, use --degrees"
        raise LimitError(text + ending, sample=exc.sample, joint=exc.joint) from None


def joint_path(argument: str, name: str, dt: float, *, bot=None, degrees: bool = False, robot_file: str | None = None):
    """The path of file ``name`` (``argument`` names it) at ``dt`` s as joint angles (rad), and
    the PathFile read; its resampling note printed.

    A file with ``q_1`` is read as a joint path (also when it has ``x, y, z`` too), its angles in
    degrees with ``degrees`` (a Cartesian path has none). With the
    robot ``bot`` (of ``robot_file``), a Cartesian path is turned into joints by its kinematics
    (on the branch of its ``home`` if it has one), and the path is checked against its limits
    (:func:`within_limits`). ValueError (exit 2) for a Cartesian path without kinematics or a
    path outside the limits, naming the file."""
    import pathlearn as pl

    from ..errors import FormatError, LimitError
    from ..io._tables import Table
    from ..io.path_files import HINT

    kinematics = getattr(bot, "kinematics", None)
    with reading(argument):
        joint_file = "q_1" in Table(name).header  # --degrees converts the angles of a joint path only
        try:
            path = pl.io.read_path(
                name,
                kind="joint" if joint_file else None,  # a file with joint and Cartesian columns: its joint angles, exact
                dt=dt,
                kinematics=kinematics,
                q0=getattr(bot, "home", None) if kinematics is not None else None,  # the branch of the inverse kinematics
                degrees=degrees and joint_file,
            )
        except FormatError as exc:  # the command line has no --columns for paths: the library's hint is not ours
            raise FormatError(str(exc).replace(HINT, "")) from None
        except LimitError as exc:  # a Cartesian path out of reach: samples counted at dt, as the message says
            raise LimitError(in_file_terms(str(exc))) from None
    print(path.note)
    if path.joints is None:
        where = f"([kinematics] in {robot_file})" if robot_file else "(a robot file with kinematics, --robot)"
        raise ValueError(f"{name}: a Cartesian path needs the robot's kinematics {where}")
    if bot is not None:
        column = "q_{}" if path.kind == "joint" else None
        within_limits(bot, path.joints, file=name, what="the path", column=column, start=path.start_time, degrees=degrees)
    return path.joints, path
