"""The tables behind logs, paths and commands: CSV or Parquet by the file's suffix.

:class:`Table` reads a file's header, then the columns asked for, converting every cell and
naming what is wrong by file, row and column. Rows are named as a user finds them: in a CSV
file by its line number (the header is line 1 when it is the first line), in a Parquet file by
the data row, counted from 1. :func:`sample_period` takes the period from a time column;
:func:`write_table` writes columns (atomically: a file appears whole or not at all).
"""

from __future__ import annotations

import csv
import os
import secrets
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._validation import MAX_SAMPLES, as_positive
from ..errors import FormatError
from ._columns import Group

__all__ = [
    "FORMATS",
    "Column",
    "Table",
    "check_jitter",
    "check_output",
    "distinct",
    "flag",
    "has_column_group",
    "joint_columns",
    "output_path",
    "parquet_module",
    "read_timed_columns",
    "sample_period",
    "table_format",
    "write_table",
]

#: File suffixes (lower case) and the table format they mean.
FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
#: What a value of each column kind is, for messages.
_EXPECTED = {"time": "a time (s)", "rad": "an angle (rad)", "deg": "an angle (deg)", "real": "a number", "bool": "0 or 1", "count": "an integer >= 0"}
#: A gap: two time stamps further apart than this many periods.
GAP = 1.5


def table_format(path, *, name: str = "path") -> str:
    """``"csv"`` or ``"parquet"`` from the suffix of ``path``; ``ValueError`` for another suffix."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"{name}: expected a file ending in {', '.join(FORMATS)} (CSV or Parquet), got {str(path)!r}")
    return FORMATS[suffix]


def flag(name: str, value) -> bool:
    """``value`` if it is True or False, else ``TypeError`` naming ``name``."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


def check_jitter(jitter) -> float:
    """``jitter`` (a share of the period) as a float in [0, 0.5)."""
    value = as_positive("jitter", jitter, allow_zero=True)
    if value >= 0.5:
        raise ValueError(f"jitter: expected a share of the period in [0, 0.5) (default 0.01, 1 %), got {jitter!r}")
    return value


@dataclass(frozen=True)
class Column:
    """One column to read: ``ours`` (e.g. ``command_1``), the file's ``name`` and its ``kind``:
    ``"time"`` (s), ``"rad"``/``"deg"`` (angles), ``"real"``, ``"bool"`` or ``"count"``."""

    ours: str
    name: str
    kind: str

    @property
    def label(self) -> str:
        return repr(self.name) if self.name == self.ours else f"{self.name!r} ({self.ours})"


class Table:
    """A CSV or Parquet file opened for reading; :attr:`header` is read at once, rows by :meth:`read`.

    Raises ``FileNotFoundError`` for a missing file, :class:`~pathlearn.FormatError` for a file
    that is not a readable table (naming it), ``ValueError`` for an unknown suffix.
    """

    def __init__(self, path, *, name: str = "path"):
        if not isinstance(path, (str, os.PathLike)):
            raise TypeError(f"{name}: expected a file name (str or path), got {type(path).__name__}")
        self.path = Path(path)
        self.format = table_format(self.path, name=name)
        if not self.path.is_file():
            what = "a folder, not a file" if self.path.is_dir() else "no such file"
            raise FileNotFoundError(f"{name}: {what}: {str(self.path)!r}")
        self._lines: list[int] = []
        self.n_rows = 0
        if self.format == "csv":
            self._header_line, self._delimiter, header = self._csv_header()
        else:
            header = self._parquet_header()
        self.header = tuple(header)

    # ------------------------------------------------------------------------------ header
    def _csv_header(self) -> tuple[int, str, list[str]]:
        try:
            with self.path.open(encoding="utf-8-sig", newline="") as fh:
                number, line = next(((k, text) for k, text in enumerate(fh, start=1) if text.strip()), (0, ""))
        except UnicodeDecodeError:
            raise FormatError(f"{self.path}: not a CSV file: not UTF-8 text (a Parquet file needs the suffix .parquet)") from None
        if not number:
            raise FormatError(f"{self.path}: empty file; expected a header line with the column names (e.g. time,command_1,...)")
        delimiter = next((d for d in (",", ";", "\t") if d in line), ",")
        header = [cell.strip() for cell in next(csv.reader([line], delimiter=delimiter, skipinitialspace=True))]
        if all(_is_number(cell) for cell in header):
            raise FormatError(f"{self.path}: line {number} holds numbers, expected a header line with the column names (e.g. time,command_1,...)")
        return number, delimiter, header

    def _parquet_header(self) -> list[str]:
        pq = parquet_module()
        try:
            self._parquet_file = pq.ParquetFile(self.path)
            self.n_rows = self._parquet_file.metadata.num_rows
            return list(self._parquet_file.schema_arrow.names)
        except Exception as exc:  # noqa: BLE001  (pyarrow raises ArrowInvalid, OSError, ... for a damaged file)
            raise FormatError(f"{self.path}: not a readable Parquet file ({type(exc).__name__}: {exc})") from None

    # -------------------------------------------------------------------------------- rows
    def where(self, k: int) -> str:
        """Where data row ``k`` (from 0) is, as the user sees the file: ``"line 7"`` or ``"row 6"``."""
        return f"line {self._lines[k]}" if self.format == "csv" else f"row {k + 1}"

    def cell(self, k: int, column: Column) -> str:
        """``"file: line 7, column 'cmd_a1' (command_1)"``, the place of a cell in messages."""
        return f"{self.path}: {self.where(k)}, column {column.label}"

    def missing(self, column: Column, hint: str = "") -> FormatError:
        """The error for a column that is not in the header."""
        shown = ", ".join(repr(c) for c in self.header[:20]) + (", ..." if len(self.header) > 20 else "")
        return FormatError(f"{self.path}: no column {column.label}; the file's columns are {shown}{hint}")

    def read(self, columns: list[Column]) -> dict[str, np.ndarray]:
        """The values of ``columns`` (each in :attr:`header`), by their ``ours``: float64 for
        time, angles and reals (finite, as in the file: no unit converted), bool, int64 counts."""
        names = [c.name for c in columns]
        for column in columns:
            if column.name not in self.header:
                raise self.missing(column)
        seen: dict[str, int] = {}
        for position, name in enumerate(self.header, start=1):
            if name in names and name in seen:
                raise FormatError(f"{self.path}: the column {name!r} appears twice in the header (fields {seen[name]} and {position}); rename one")
            seen.setdefault(name, position)
        if self.format == "csv":
            cells = self._csv_cells([self.header.index(n) for n in names])
            return {c.ours: self._from_text(c, cells[i]) for i, c in enumerate(columns)}
        return self._parquet_columns(columns)

    def _csv_cells(self, indices: list[int]) -> list[list[str]]:
        out: list[list[str]] = [[] for _ in indices]
        lines = self._lines
        width = len(self.header)
        try:
            with self.path.open(encoding="utf-8-sig", newline="") as fh:
                reader = csv.reader(fh, delimiter=self._delimiter, skipinitialspace=True)
                for row in reader:
                    if reader.line_num <= self._header_line or not row or (len(row) == 1 and not row[0].strip()):
                        continue  # the header, and blank lines
                    if len(row) != width:
                        raise FormatError(f"{self.path}: line {reader.line_num}: {len(row)} fields, but the header (line {self._header_line}) has {width}")
                    if len(lines) >= MAX_SAMPLES:
                        raise FormatError(f"{self.path}: more than {MAX_SAMPLES:.0e} data rows (pathlearn._validation.MAX_SAMPLES)")
                    lines.append(reader.line_num)
                    for column, index in zip(out, indices):
                        column.append(row[index])
        except csv.Error as exc:
            raise FormatError(f"{self.path}: line {reader.line_num}: not readable as CSV ({exc})") from None
        except UnicodeDecodeError:
            raise FormatError(f"{self.path}: not a CSV file: not UTF-8 text after line {len(lines) + self._header_line}") from None
        self.n_rows = len(lines)
        return out

    def _from_text(self, column: Column, cells: list[str]) -> np.ndarray:
        """Cells of text as the column's kind; the first bad cell is named."""
        if column.kind == "bool":
            words = {"0": False, "1": True, "false": False, "true": True}
            out = np.empty(len(cells), dtype=bool)
            for k, cell in enumerate(cells):
                value = words.get(cell.strip().lower())
                if value is None:
                    raise FormatError(f"{self.cell(k, column)}: {cell!r} is not {_EXPECTED['bool']} (or true/false)")
                out[k] = value
            return out
        try:
            values = np.array(cells, dtype=np.float64)
        except ValueError:
            for k, cell in enumerate(cells):
                if not cell.strip():
                    raise FormatError(f"{self.cell(k, column)}: empty cell, expected {_EXPECTED[column.kind]}") from None
                if not _is_number(cell):
                    raise FormatError(f"{self.cell(k, column)}: {cell!r} is not a number, expected {_EXPECTED[column.kind]}") from None
            values = np.array([float(cell) for cell in cells])  # what numpy refused but float() takes
        return self._checked(column, values, cells)

    def _checked(self, column: Column, values: np.ndarray, cells=None) -> np.ndarray:
        """Finite floats (and whole, >= 0 for counts) or an error naming the first bad cell."""
        bad = ~np.isfinite(values)
        if bad.any():
            k = int(np.argmax(bad))
            shown = repr(cells[k]) if cells is not None else str(values[k])
            raise FormatError(f"{self.cell(k, column)}: {shown} is not a finite number (NaN or infinite), expected {_EXPECTED[column.kind]}")
        if column.kind == "count":
            bad = (values < 0) | (values != np.round(values))
            if bad.any():
                k = int(np.argmax(bad))
                raise FormatError(f"{self.cell(k, column)}: {values[k]!r} is not {_EXPECTED['count']}")
            return values.astype(np.int64)
        return values

    def _parquet_columns(self, columns: list[Column]) -> dict[str, np.ndarray]:
        import pyarrow as pa

        try:
            table = self._parquet_file.read(columns=[c.name for c in columns])
        except Exception as exc:  # noqa: BLE001  (damaged pages: ArrowInvalid, OSError, ...)
            raise FormatError(f"{self.path}: not a readable Parquet file ({type(exc).__name__}: {exc})") from None
        self.n_rows = table.num_rows
        if self.n_rows > MAX_SAMPLES:
            raise FormatError(f"{self.path}: more than {MAX_SAMPLES:.0e} data rows (pathlearn._validation.MAX_SAMPLES)")
        out = {}
        for column in columns:
            array = table.column(column.name).combine_chunks()
            if array.null_count:
                k = int(np.argmax(array.is_null().to_numpy(zero_copy_only=False)))
                raise FormatError(f"{self.cell(k, column)}: empty cell (null), expected {_EXPECTED[column.kind]}")
            kind = array.type
            if pa.types.is_string(kind) or pa.types.is_large_string(kind):
                out[column.ours] = self._from_text(column, [str(v) for v in array.to_pylist()])
            elif column.kind == "bool" and pa.types.is_boolean(kind):
                out[column.ours] = array.to_numpy(zero_copy_only=False).astype(bool)
            elif column.kind == "count" and pa.types.is_integer(kind):
                values = array.to_numpy(zero_copy_only=False).astype(np.int64)
                if (values < 0).any():
                    k = int(np.argmax(values < 0))
                    raise FormatError(f"{self.cell(k, column)}: {values[k]} is not {_EXPECTED['count']}")
                out[column.ours] = values
            elif pa.types.is_integer(kind) or pa.types.is_floating(kind) or pa.types.is_decimal(kind):
                values = array.cast(pa.float64()).to_numpy(zero_copy_only=False)
                if column.kind == "bool":
                    bad = (values != 0) & (values != 1)
                    if bad.any():
                        k = int(np.argmax(bad))
                        raise FormatError(f"{self.cell(k, column)}: {values[k]!r} is not {_EXPECTED['bool']}")
                    out[column.ours] = values == 1
                else:
                    out[column.ours] = self._checked(column, np.array(values, dtype=np.float64))
            else:
                raise FormatError(f"{self.path}: column {column.label} holds {kind} values, expected numbers: {_EXPECTED[column.kind]}")
        return out


def joint_columns(table: Table, group: Group, n_joints: int | None, kind: str, hint: str) -> list[Column]:
    """The columns of ``group`` for ``n_joints`` joints, or as many as the file has (at least
    one); a missing one is a :class:`~pathlearn.FormatError` ending in ``hint``."""
    if n_joints is None:
        n_joints = group.count(table.header)
        if n_joints == 0:
            raise table.missing(Column(group.ours(1), group.name(1), kind), hint)
    try:
        group.check_count(n_joints)
    except ValueError as exc:
        raise ValueError(f"{exc} (in {table.path})") from None
    columns = [Column(group.ours(i), group.name(i), kind) for i in range(1, n_joints + 1)]
    for column in columns:
        if column.name not in table.header:
            raise table.missing(column, hint)
    return columns


def has_column_group(table: Table, columns: list[Column], hint: str, *, asked=()) -> bool:
    """Whether ``table`` has the group ``columns``, which a file has all of or none of: False when
    none of them is in its header (nor, by our name, in ``asked``: a ``columns=`` mapping that
    asks for the group), True when all are; a group in part is refused, naming the first column
    missing, followed by ``hint``."""
    if not any(c.name in table.header or c.ours in asked for c in columns):
        return False
    for column in columns:
        if column.name not in table.header:
            raise table.missing(column, hint)
    return True


def distinct(path, columns: list[Column]) -> None:
    """Refuse a ``columns`` mapping that sends two of our columns to one of the file's."""
    seen: dict[str, str] = {}
    for column in columns:
        if column.name in seen:
            raise ValueError(f"columns: {seen[column.name]} and {column.ours} both name the column {column.name!r} of {path}")
        seen[column.name] = column.ours


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def parquet_module():
    """``pyarrow.parquet``, or an ImportError that says what to install."""
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise ImportError('Parquet files need pyarrow: pip install "pathlearn[parquet]" (or pip install pyarrow), or use a .csv file') from None
    return pq


def read_timed_columns(table: Table, columns: list[Column], time: Column, jitter: float) -> tuple[dict[str, np.ndarray], float]:
    """The ``columns`` of ``table`` (ours to values; :func:`distinct`, ``time`` among them) and
    the period (s) of its time column ``time`` (:func:`sample_period`). A table of fewer than 2
    data rows, which has no period, is refused."""
    distinct(table.path, columns)
    values = table.read(columns)
    if table.n_rows < 2:
        raise FormatError(
            f"{table.path}: {table.n_rows} data row{'' if table.n_rows == 1 else 's'}, expected at least 2 (the period is taken from the time column)"
        )
    return values, sample_period(table, values[time.ours], time, jitter)


def sample_period(table: Table, t: np.ndarray, column: Column, jitter: float) -> float:
    """The period (s) of the time stamps ``t`` (n >= 2) of ``table``'s ``column``.

    The stamps must increase, without gaps (no interval above :data:`GAP` times the median
    one), and lie within ``jitter`` periods (plus 1e-9 of one, for rounding) of the uniform grid
    ``t0 + k T`` fitted to them by least squares (else the row furthest off is named); ``T`` is
    given as the shortest decimal within 1e-9 of the fitted one. When the stamps are exactly
    ``t[0] + k * (t[1] - t[0])`` (as :func:`write_table`'s callers write them), ``T`` is
    ``t[1] - t[0]`` exactly, so that a written period reads back bit for bit.
    """
    n = t.size
    step = np.diff(t)
    bad = step <= 0
    if bad.any():
        k = int(np.argmax(bad)) + 1
        if step[k - 1] == 0:
            raise FormatError(f"{table.cell(k, column)}: {float(t[k])!r} s repeats the time of the row before (a duplicated row?); times must increase")
        raise FormatError(f"{table.cell(k, column)}: {float(t[k])!r} s is before the time of the row before, {float(t[k - 1])!r} s; times must increase")
    typical = float(np.median(step))
    gap = step > GAP * typical
    if gap.any():
        k = int(np.argmax(gap)) + 1
        periods = step[k - 1] / typical
        raise FormatError(
            f"{table.cell(k, column)}: {float(t[k])!r} s comes {step[k - 1]:.6g} s after the row before, {periods:.3g} periods of {typical:.6g} s: "
            f"a gap (about {max(round(periods) - 1, 1)} missing rows)"
        )
    period, start = _grid(t)
    deviation = t - (start + np.arange(n) * period)
    over = np.abs(deviation) > (jitter + 1e-9) * period
    if over.any():
        k = int(np.argmax(np.abs(deviation)))  # the row furthest off (one stamp off also tilts the fitted grid at the ends)
        raise FormatError(
            f"{table.cell(k, column)}: {float(t[k])!r} s is {deviation[k]:+.3g} s off the uniform grid {start:.9g} s + k * {period:.6g} s, "
            f"more than jitter = {jitter:g} of the period ({jitter * period:.3g} s)"
        )
    return period


def _grid(t: np.ndarray) -> tuple[float, float]:
    """``(T, t0)`` (s) of the uniform grid ``t0 + k T`` through the stamps ``t``: exactly
    ``(t[1] - t[0], t[0])`` when the stamps are that grid bit for bit, else the least-squares line
    with ``T`` as the shortest decimal within 1e-9 of the fitted one."""
    n = t.size
    exact = float(t[1] - t[0])
    k = np.arange(n)
    if np.array_equal(t[0] + k * exact, t):
        return exact, float(t[0])
    shifted = t - t[0]  # precision for stamps far from 0 (a controller's clock)
    km = k - k.mean()
    fitted = float(np.dot(km, shifted - shifted.mean()) / np.dot(km, km))
    period = fitted
    for digits in range(1, 18):
        tidy = float(f"{fitted:.{digits}g}")
        if abs(tidy - fitted) <= 1e-9 * fitted:
            period = tidy
            break
    return period, float(t[0] + shifted.mean() - period * k.mean())


def output_path(path, *, overwrite: bool, name: str = "path") -> Path:
    """``path`` checked for writing a table (public as :func:`pathlearn.io.check_output`)."""
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{name}: expected a file name (str or path), got {type(path).__name__}")
    if not isinstance(overwrite, bool):
        raise TypeError(f"overwrite: expected True or False, got {overwrite!r}")
    out = Path(path)
    table_format(out, name=name)
    if out.is_dir():
        raise IsADirectoryError(f"{name}: {str(out)!r} is a folder, expected a file name")
    if not out.parent.is_dir():
        if out.parent.exists():
            raise NotADirectoryError(f"{name}: {str(out.parent)!r} is a file, not a folder, so {str(out)!r} cannot be written")
        raise FileNotFoundError(f"{name}: the folder {str(out.parent)!r} of {str(out)!r} does not exist")
    if out.exists() and not overwrite:
        raise FileExistsError(f"{name}: {str(out)!r} exists; pass overwrite=True to replace it")
    return out


def check_output(path, *, overwrite=False) -> Path:
    """Check that a log or command file can be written to ``path``, before any work is done.

    The checks :func:`~pathlearn.io.write_log` and :func:`~pathlearn.io.write_commands` make:
    a ``.csv``, ``.parquet`` or ``.pq`` suffix, an existing folder, not a folder itself, and no
    existing file unless ``overwrite`` (what a command line's ``--force`` says).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError (unknown suffix), FileNotFoundError (no such folder), NotADirectoryError (the
    folder is a file), IsADirectoryError, FileExistsError (an existing file without
    ``overwrite``), TypeError
    """
    return output_path(path, overwrite=overwrite)


def write_table(path: Path, columns: dict[str, np.ndarray], *, overwrite: bool) -> Path:
    """Write ``columns`` (file name -> 1-D float64, int64 or bool array, equal lengths) to
    ``path`` (checked by :func:`output_path`), CSV or Parquet by its suffix.

    CSV: a header line, then one line per row, floats in Python's shortest repr (they read back
    bit for bit), integers as they are, booleans as 0 and 1. The file is written next to its
    final name and renamed into place, so that a failure leaves no partial file.
    """
    out = output_path(path, overwrite=overwrite)
    fmt = table_format(out)
    temporary = out.with_name(f".{out.name}.{secrets.token_hex(4)}.tmp")
    try:
        if fmt == "csv":
            cells = [(a.astype(np.int64) if a.dtype == bool else a).tolist() for a in columns.values()]
            with temporary.open("x", encoding="utf-8", newline="") as fh:
                writer = csv.writer(fh, lineterminator="\n")
                writer.writerow(list(columns))
                writer.writerows(zip(*cells))
        else:
            pq = parquet_module()  # first: without pyarrow, its message says what to install
            import pyarrow as pa

            pq.write_table(pa.table({name: pa.array(values) for name, values in columns.items()}), temporary)
        if out.exists() and not overwrite:  # appeared meanwhile
            raise FileExistsError(f"path: {str(out)!r} exists; pass overwrite=True to replace it")
        os.replace(temporary, out)
    finally:
        temporary.unlink(missing_ok=True)
    return out
