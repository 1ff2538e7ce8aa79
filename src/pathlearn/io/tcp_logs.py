"""Logs of an external TCP sensor (a laser tracker) as :class:`pathlearn.TcpMeasurement`, and a
sensor that reads them, one file per run, for learning from measurements recorded outside
pathlearn.

Layout (our column names; ``columns=`` maps them to a file's own, as :func:`~pathlearn.io.read_log`):

============================  ======  ================================================
column                        unit    holds
============================  ======  ================================================
``time``                      s       the sensor's time stamps, strictly increasing, in
                                      its own clock (gaps where it lost the target)
``x``, ``y``, ``z``           m       the TCP in the robot's base frame (mm with
                                      ``unit="mm"``, as trackers often export)
``qw, qx, qy, qz`` (optional) 1       the tool orientation (a 6-DOF probe), all four or none
============================  ======  ================================================
"""

from __future__ import annotations

import time as _time
from pathlib import Path

import numpy as np

from .._validation import as_positive
from ..errors import FormatError
from ..interfaces import Run, TcpMeasurement
from ._columns import resolve_mapping
from ._tables import Column, Table, distinct, has_column_group, output_path, write_table

__all__ = ["TcpLog", "read_tcp_log", "write_tcp_log", "UNITS"]

#: Position units a log may be in, and their size in metres.
UNITS = {"m": 1.0, "mm": 1e-3}
_POSITION = ("x", "y", "z")
_QUATERNION = ("qw", "qx", "qy", "qz")
_SINGLES = ("time", *_POSITION, *_QUATERNION)
#: A quaternion whose norm differs from 1 by more than this is refused; closer ones are normalised.
_QUATERNION_TOLERANCE = 1e-3
_HINT = "; name the file's columns with columns=, e.g. {'time': 't', 'x': 'X', 'y': 'Y', 'z': 'Z'}"


def _unit(unit) -> float:
    if unit not in UNITS:
        raise ValueError(f"unit: expected one of {', '.join(map(repr, UNITS))}, got {unit!r}")
    return UNITS[unit]


def read_tcp_log(path, *, unit="m", columns=None) -> TcpMeasurement:
    """A :class:`~pathlearn.TcpMeasurement` from a sensor's log (CSV or Parquet, by the suffix).

    Parameters
    ----------
    path : str or path, ``.csv``, ``.parquet`` or ``.pq``; layout in the module's docstring
    unit : "m" or "mm", the unit of the position columns
    columns : dict, optional, our column names to the file's (e.g. ``{"time": "t", "x": "X"}``)

    Raises
    ------
    FileNotFoundError
        No such file.
    FormatError
        A file that is no table, a missing column, fewer than 2 rows, a bad cell, times that do
        not increase, a quaternion that is not a unit one; naming the file, the row and the column.
    """
    scale = _unit(unit)
    mapping = resolve_mapping(columns, singles=_SINGLES, groups=())
    table = Table(path)
    wanted = [Column("time", mapping.single("time"), "time"), *(Column(key, mapping.single(key), "real") for key in _POSITION)]
    for column in wanted:
        if column.name not in table.header:
            raise table.missing(column, _HINT)
    quaternion = [Column(key, mapping.single(key), "real") for key in _QUATERNION]
    has_quaternion = has_column_group(table, quaternion, f"; a sensor log has all four of {', '.join(_QUATERNION)} or none", asked=columns or {})
    if has_quaternion:
        wanted += quaternion
    distinct(table.path, wanted)
    values = table.read(wanted)
    if table.n_rows < 2:
        raise FormatError(f"{table.path}: {table.n_rows} data row{'' if table.n_rows == 1 else 's'}, expected at least 2 measurements")
    t = values["time"]
    back = np.diff(t) <= 0
    if back.any():
        k = int(np.argmax(back)) + 1
        raise FormatError(f"{table.cell(k, wanted[0])}: {float(t[k])!r} s after {float(t[k - 1])!r} s, expected strictly increasing time stamps")
    orientation = None
    if has_quaternion:
        q = np.column_stack([values[key] for key in _QUATERNION])
        norm = np.linalg.norm(q, axis=1)
        bad = np.abs(norm - 1.0) > _QUATERNION_TOLERANCE
        if bad.any():
            k = int(np.argmax(bad))
            raise FormatError(f"{table.path}: {table.where(k)}: the quaternion (qw, qx, qy, qz) has norm {norm[k]:.6g}, expected 1 (a unit quaternion)")
        orientation = q / norm[:, None]
    return TcpMeasurement(time=t, position=np.column_stack([values[key] for key in _POSITION]) * scale, orientation=orientation)


def write_tcp_log(path, measurement: TcpMeasurement, *, unit="m", overwrite=False) -> Path:
    """Write ``measurement`` as a log that :func:`read_tcp_log` reads back (CSV: bit for bit in
    metres). Returns the file written; an existing one is replaced only with ``overwrite``."""
    if not isinstance(measurement, TcpMeasurement):
        raise TypeError(f"measurement: expected a pathlearn.TcpMeasurement, got {type(measurement).__name__}")
    scale = _unit(unit)
    out = output_path(path, overwrite=overwrite)
    data = {"time": np.asarray(measurement.time)}
    data.update({name: measurement.position[:, i] / scale for i, name in enumerate(_POSITION)})
    if measurement.orientation is not None:
        data.update({name: measurement.orientation[:, i] for i, name in enumerate(_QUATERNION)})
    return write_table(out, data, overwrite=overwrite)


class TcpLog:
    """A :class:`~pathlearn.TcpSensor` that reads the sensor's log of each run from a file.

    For learning from a tracker that pathlearn does not drive: after each run the tracker's
    software (or its operator) exports the run's measurement as ``pattern.format(run=i)``, ``i``
    counting the runs from 0 (``run{run}.csv`` -> ``run0.csv``, ``run1.csv``, ...), and
    :meth:`measure` reads it, waiting up to ``wait`` seconds for it to appear (and to stop
    growing).

    Parameters
    ----------
    pattern : str, a file name with ``{run}`` (e.g. ``"tracker/run{run}.csv"``)
    unit : "m" or "mm", the logs' position unit
    columns : dict, optional, as :func:`read_tcp_log`
    wait : float s, how long to wait for each file (0: it must be there)
    on_wait : callable(str) or None, told once per run what is awaited (e.g. ``print``)
    """

    def __init__(self, pattern: str, *, unit="m", columns=None, wait: float = 600.0, on_wait=None):
        if not isinstance(pattern, str) or "{run}" not in pattern:
            raise ValueError(f"pattern: expected a file name with {{run}} for the run's number, e.g. 'tracker/run{{run}}.csv', got {pattern!r}")
        try:
            pattern.format(run=0)
        except (KeyError, IndexError, ValueError) as exc:
            raise ValueError(f"pattern: {pattern!r} is not a file name with only {{run}} to fill in ({exc})") from None
        _unit(unit)
        self.pattern, self.unit, self.columns = pattern, unit, columns
        self.wait = as_positive("wait", wait, allow_zero=True)
        self.on_wait = on_wait
        self.runs_read = 0

    def path(self, run_index: int) -> Path:
        """The file of run ``run_index``."""
        return Path(self.pattern.format(run=run_index))

    def measure(self, run: Run) -> TcpMeasurement:
        """The next run's log, read once it exists and has stopped growing; ``FileNotFoundError``
        after ``wait`` seconds without it."""
        path = self.path(self.runs_read)
        if not path.is_file():
            if self.on_wait is not None:
                self.on_wait(f"waiting up to {self.wait:g} s for {path}, the sensor's log of run {self.runs_read}")
            deadline = _time.monotonic() + self.wait
            while not path.is_file():
                if _time.monotonic() >= deadline:
                    raise FileNotFoundError(f"sensor log: no file {str(path)!r} for run {self.runs_read} after {self.wait:g} s")
                _time.sleep(0.2)
            size = -1
            while path.stat().st_size != size:  # still being written
                size = path.stat().st_size
                _time.sleep(0.2)
        measurement = read_tcp_log(path, unit=self.unit, columns=self.columns)
        self.runs_read += 1
        return measurement
