"""Logs of commands and measured joint positions: a :class:`pathlearn.Run` to and from CSV or Parquet.

Layout (our column names; ``columns=`` maps them to a file's own, see :mod:`._columns`):

=========================================  ======  ========================================
column                                     unit    holds
=========================================  ======  ========================================
``time``                                   s       the sample instants, uniform
``command_1`` .. ``command_n``             rad     what was sent (``Run.command``)
``measured_1`` .. ``measured_n``           rad     what the encoders read (``Run.measured``)
``true_1`` .. ``true_n`` (optional)        rad     link-side angles (``Run.true``, simulators)
``force_x`` .. ``force_z``, ``torque_x``   N, N m  the wrist sensor (``Run.wrench``, all six
.. ``torque_z`` (optional)                         or none)
``received``, ``latency`` (optional)       s       a controller loop's per-cycle record
``late`` (optional)                        0/1
``missed``, ``sequence`` (optional)        counts
=========================================  ======  ========================================

Other columns of a file are ignored. Angles are radians, or degrees with ``degrees=True``. The
period is taken from the time column (:func:`read_log`); the first time stamp may be anything,
the run starts at its row. ``Run.safety`` and ``Run.lead_in`` (not per-row data) are not stored.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_count
from ..errors import FormatError
from ..interfaces import Run
from ._columns import ColumnMap, resolve_mapping
from ._tables import Column, Table, check_jitter, distinct, flag, has_column_group, joint_columns, output_path, read_timed_columns, write_table

__all__ = ["read_log", "write_log", "LOG_GROUPS", "LOG_SINGLES"]

#: The wrist sensor's columns (N, N m), in ``Run.wrench``'s order.
WRENCH = ("force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z")
#: A controller loop's per-cycle columns and their kinds.
CYCLE = {"received": "real", "latency": "real", "late": "bool", "missed": "count", "sequence": "count"}
#: Single columns and per-joint groups of a log (the keys ``columns=`` takes).
LOG_SINGLES = ("time", *WRENCH, *CYCLE)
LOG_GROUPS = ("command", "measured", "true")
#: What to say when a column is missing.
HINT = "; name the file's columns with columns=, e.g. {'time': 't', 'command': 'cmd_{}', 'measured': 'act_{}'}"


def read_log(path, *, n_joints=None, degrees=False, columns=None, jitter=0.01) -> Run:
    """A :class:`pathlearn.Run` from a log file (CSV or Parquet, by the suffix).

    Parameters
    ----------
    path : str or path, a ``.csv``, ``.parquet`` or ``.pq`` file; layout in the module's docstring
    n_joints : int, optional
        Joints to read (``command_1 .. command_n``); default: as many ``command_i`` as the file
        has, from 1 on, and then exactly as many ``measured_i`` (and ``true_i``).
    degrees : bool
        The file's angles (command, measured, true) are in degrees; the Run is in radians.
    columns : dict, optional
        Our column names to the file's, e.g. ``{"time": "t", "command": "cmd_a{}", "measured":
        ["act1", "act2"]}``: a single column by its name, a group by a pattern (``{}`` is the joint
        number, from 1) or a list of names, one group column as ``"command_2"``. See
        :func:`pathlearn.io.parse_columns` for the command line's form.
    jitter : float, share of the period, in [0, 0.5)
        How far a time stamp may lie from the uniform grid fitted to the stamps (least squares),
        as a share of the period (default 0.01: 1 %).

    Returns
    -------
    Run
        ``dt`` from the time column (a period written by :func:`write_log` reads back exactly),
        row ``k`` at ``k * dt`` (the first time stamp dropped), arrays in rad.

    Raises
    ------
    FileNotFoundError
        No such file.
    FormatError
        A file that is no table, a missing column, fewer than 2 rows, an empty, non-numeric or
        NaN cell, a field count that differs from the header's, time stamps that repeat, go
        back, leave a gap or lie further than ``jitter`` from the grid; naming the file, the
        row (CSV: the line number, the header being line 1; Parquet: the data row from 1) and
        the column.
    ValueError, TypeError
        A bad argument (``columns``, ``n_joints``, ``jitter``) or an unknown suffix.
    """
    jitter = check_jitter(jitter)
    degrees = flag("degrees", degrees)
    if n_joints is not None:
        n_joints = as_count("n_joints", n_joints, minimum=1)
    mapping = resolve_mapping(columns, singles=LOG_SINGLES, groups=LOG_GROUPS)
    table = Table(path)
    angle = "deg" if degrees else "rad"
    time = Column("time", mapping.single("time"), "time")
    if time.name not in table.header:
        raise table.missing(time, HINT)
    command = joint_columns(table, mapping.groups["command"], n_joints, angle, HINT)
    n = len(command)
    counted = n_joints is None and mapping.groups["command"].names is None  # n from the file, not from the caller
    wanted = [time, *command, *_dependent(table, mapping, "measured", n, counted, required=True)]
    true = _dependent(table, mapping, "true", n, counted, required=_mapped(columns, "true"))
    wanted += true
    wrench = [Column(key, mapping.single(key), "real") for key in WRENCH]
    has_wrench = has_column_group(table, wrench, f"; a log has all six of {', '.join(WRENCH)} or none", asked=columns or {})
    if has_wrench:
        wanted += wrench
    cycle = [Column(key, mapping.single(key), kind) for key, kind in CYCLE.items()]
    for column in cycle:
        if column.ours in (columns or {}) and column.name not in table.header:
            raise table.missing(column, HINT)
    wanted += [c for c in cycle if c.name in table.header]
    values, dt = read_timed_columns(table, wanted, time, jitter)

    def stack(group: str) -> np.ndarray:
        q = np.column_stack([values[f"{group}_{i}"] for i in range(1, n + 1)])
        return np.radians(q) if degrees else q

    cycle_fields = {key: values.get(key) for key in CYCLE}
    return Run(
        dt=dt,
        command=stack("command"),
        measured=stack("measured"),
        true=stack("true") if true else None,
        wrench=np.column_stack([values[key] for key in WRENCH]) if has_wrench else None,
        received=cycle_fields["received"],
        latency=cycle_fields["latency"],
        late=cycle_fields["late"],
        missed=cycle_fields["missed"],
        sequence=cycle_fields["sequence"],
    )


def _mapped(columns, group: str) -> bool:
    """Whether ``columns`` names the group or one of its columns (then the file must have them)."""
    return bool(columns) and any(k == group or str(k).startswith(f"{group}_") for k in columns)


def _dependent(table: Table, mapping: ColumnMap, key: str, n: int, counted: bool, *, required: bool) -> list[Column]:
    """The ``n`` columns of group ``key``; none if the group is optional and absent. When ``n`` was
    counted from the file, a group with more columns than that is refused too."""
    group = mapping.groups[key]
    try:
        group.check_count(n)
    except ValueError as exc:
        raise ValueError(f"{exc} (in {table.path})") from None
    columns = [Column(group.ours(i), group.name(i), "rad") for i in range(1, n + 1)]
    if not required and columns[0].name not in table.header:
        return []
    for column in columns:
        if column.name not in table.header:
            raise table.missing(column, HINT)
    if counted and group.names is None and group.name(n + 1) in table.header:
        first = mapping.groups["command"]
        raise FormatError(
            f"{table.path}: {group.count(table.header)} {key} columns ({group.name(1)!r} ..) but {n} command column{'' if n == 1 else 's'} ({first.name(1)!r} ..); "
            "pass n_joints= to read the first joints only"
        )
    return columns


def write_log(path, run: Run, *, degrees=False, columns=None, overwrite=False):
    """Write ``run`` as a log that :func:`read_log` reads back to the same :class:`~pathlearn.Run`.

    Columns: ``time`` (``k * run.dt``, s), ``command_1..n``, ``measured_1..n``, then
    ``true_1..n``, the wrench and the per-cycle columns where the run has them (the module's
    docstring). CSV floats are written in Python's shortest round-trip form, so the arrays and
    ``dt`` read back bit for bit (with ``degrees=True`` to within the conversion's rounding);
    Parquet stores float64. ``Run.safety`` and ``Run.lead_in`` are not written.

    Parameters
    ----------
    path : str or path, ending in ``.csv``, ``.parquet`` or ``.pq``
    run : Run
    degrees : bool, write the angles in degrees
    columns : dict, optional, our column names to the file's (as :func:`read_log`)
    overwrite : bool, replace an existing file (default: refuse, ``FileExistsError``)

    Returns
    -------
    pathlib.Path, the file written
    """
    if not isinstance(run, Run):
        raise TypeError(f"run: expected a pathlearn.Run, got {type(run).__name__}")
    degrees = flag("degrees", degrees)
    out = output_path(path, overwrite=overwrite)
    mapping = resolve_mapping(columns, singles=LOG_SINGLES, groups=LOG_GROUPS)
    n = run.n_joints
    data: dict[str, np.ndarray] = {}
    names: list[Column] = [Column("time", mapping.single("time"), "time")]
    data[names[0].name] = np.arange(run.n_samples) * run.dt
    for key in LOG_GROUPS:
        q = getattr(run, key)
        if q is None:
            continue
        group = mapping.groups[key]
        group.check_count(n)
        q = np.degrees(q) if degrees else np.asarray(q)
        for i in range(1, n + 1):
            names.append(Column(group.ours(i), group.name(i), "rad"))
            data[group.name(i)] = np.array(q[:, i - 1], dtype=np.float64)
    if run.wrench is not None:
        for j, key in enumerate(WRENCH):
            names.append(Column(key, mapping.single(key), "real"))
            data[mapping.single(key)] = np.array(run.wrench[:, j], dtype=np.float64)
    for key in CYCLE:
        value = getattr(run, key)
        if value is not None:
            names.append(Column(key, mapping.single(key), CYCLE[key]))
            data[mapping.single(key)] = np.asarray(value).copy()
    distinct(out, names)
    return write_table(out, data, overwrite=overwrite)
