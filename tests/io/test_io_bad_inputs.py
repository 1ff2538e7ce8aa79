"""Bad logs, paths and command files: every case raises the right exception with a message that
names the file, the row as the user sees it (CSV: the line number, the header being line 1;
Parquet: the data row from 1) and the column, and leaves the file as it was.

One row per case: ``(id, make, exception, match)``; ``make(tmp_path)`` returns ``(function, args,
kwargs)``.
"""

from __future__ import annotations

import re

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import pathlearn as pl

GOOD = "time,command_1,command_2,measured_1,measured_2\n0.0,0.1,0.2,0.1,0.2\n0.01,0.11,0.21,0.1,0.2\n0.02,0.12,0.22,0.11,0.21\n0.03,0.13,0.23,0.12,0.22\n"


def csv_log(text, name="log.csv", **kwargs):
    """read_log on a CSV file holding ``text``."""

    def make(tmp_path):
        path = tmp_path / name
        path.write_bytes(text.encode() if isinstance(text, str) else text)
        return pl.io.read_log, (path,), kwargs

    return make


def edited(line: int, new: str, **kwargs):
    """read_log on GOOD with its line ``line`` (1-based) replaced by ``new``."""
    lines = GOOD.splitlines()
    lines[line - 1] = new
    return csv_log("\n".join(lines) + "\n", **kwargs)


def parquet_log(edit, **kwargs):
    """read_log on a Parquet file of GOOD's columns after ``edit(dict of lists)``."""

    def make(tmp_path):
        rows = [line.split(",") for line in GOOD.splitlines()]
        columns = {name: [float(r[i]) for r in rows[1:]] for i, name in enumerate(rows[0])}
        path = tmp_path / "log.parquet"
        pq.write_table(pa.table(edit(columns)), path)
        return pl.io.read_log, (path,), kwargs

    return make


def setitem(name, index, value):
    def edit(columns):
        columns[name][index] = value
        return columns

    return edit


def retype(name, values):
    def edit(columns):
        columns[name] = values
        return columns

    return edit


def csv_path(text, **kwargs):
    def make(tmp_path):
        path = tmp_path / "path.csv"
        path.write_text(text)
        return pl.io.read_path, (path,), {"dt": 0.01, **kwargs}

    return make


CART = "time,x,y,z,qw,qx,qy,qz\n0,1,0,1,1,0,0,0\n0.01,1.01,0,1,1,0,0,0\n0.02,1.02,0,1,0.7071068,0.7071068,0,0\n"


def commands(write_args=(), **kwargs):
    def make(tmp_path):
        u = np.zeros((5, 2)) if not write_args else write_args[0]
        return pl.io.write_commands, (tmp_path / kwargs.pop("name", "u.csv"), u, 0.01), kwargs

    return make


def existing(tmp_path_name="u.csv"):
    def make(tmp_path):
        (tmp_path / tmp_path_name).write_text("keep\n")
        return pl.io.write_commands, (tmp_path / tmp_path_name, np.zeros((3, 2)), 0.01), {}

    return make


def under_a_file():
    def make(tmp_path):
        (tmp_path / "keep.txt").write_text("keep\n")
        return pl.io.write_commands, (tmp_path / "keep.txt" / "u.csv", np.zeros((3, 2)), 0.01), {}

    return make


FE = pl.FormatError
LIMITS2 = pl.JointLimits([-1.0, -1.0], [1.0, 1.0], [1.0, 1.0], [100.0, 100.0])

CASES = [
    # ------------------------------------------------------------------------ the file itself
    ("missing file", lambda p: (pl.io.read_log, (p / "nope.csv",), {}), FileNotFoundError, r"no such file: '.*nope\.csv'"),
    ("a folder", lambda p: (pl.io.read_log, (p / "dir.csv",), {}) if (p / "dir.csv").mkdir() is None else None, FileNotFoundError, r"a folder, not a file"),
    ("unknown suffix", lambda p: (pl.io.read_log, (p / "log.txt",), {}), ValueError, r"path: expected a file ending in \.csv, \.parquet, \.pq"),
    ("empty file", csv_log(""), FE, r"log\.csv: empty file; expected a header line"),
    ("no header", csv_log("0.0,0.1\n0.01,0.2\n"), FE, r"log\.csv: line 1 holds numbers, expected a header line"),
    ("not utf-8", csv_log(b"time,command_1\n\xff\xfe\x00\x01\n"), FE, r"log\.csv: not a CSV file: not UTF-8 text"),
    (
        "parquet damaged",
        lambda p: (pl.io.read_log, ((p / "log.parquet"),), {}) if (p / "log.parquet").write_bytes(b"PAR1garbage") else None,
        FE,
        r"log\.parquet: not a readable Parquet file",
    ),
    # ------------------------------------------------------------------------ columns
    ("no time column", csv_log(GOOD.replace("time", "t")), FE, r"log\.csv: no column 'time'; the file's columns are 't', 'command_1'.*columns="),
    ("no command column", csv_log(GOOD.replace("command", "cmd")), FE, r"log\.csv: no column 'command_1'"),
    ("a measured column missing", csv_log(GOOD.replace("measured_2", "measured_x")), FE, r"log\.csv: no column 'measured_2'"),
    (
        "more measured than commands",
        csv_log(GOOD.replace("command_2", "other")),
        FE,
        r"log\.csv: 2 measured columns \('measured_1' \.\.\) but 1 command column .* pass n_joints=",
    ),
    ("a mapped column missing", csv_log(GOOD, columns={"time": "t"}), FE, r"log\.csv: no column 't' \(time\)"),
    ("n_joints above the file's", csv_log(GOOD, n_joints=3), FE, r"log\.csv: no column 'command_3'"),
    (
        "column twice",
        csv_log(GOOD.replace("\n", ",0\n").replace("measured_2,0", "measured_2,command_1")),
        FE,
        r"log\.csv: the column 'command_1' appears twice in the header \(fields 2 and 6\)",
    ),
    (
        "a partial wrench",
        csv_log(GOOD.replace("\n", ",0\n").replace("measured_2,0", "measured_2,force_x")),
        FE,
        r"log\.csv: no column 'force_y'; the file's columns are .*; a log has all six of force_x",
    ),
    # ------------------------------------------------------------------------ rows and cells
    ("header only", csv_log(GOOD.splitlines()[0] + "\n"), FE, r"log\.csv: 0 data rows, expected at least 2"),
    (
        "one row",
        csv_log("\n".join(GOOD.splitlines()[:2]) + "\n"),
        FE,
        r"log\.csv: 1 data row, expected at least 2 \(the period is taken from the time column\)",
    ),
    ("a short row", edited(3, "0.01,0.11,0.21,0.1"), FE, r"log\.csv: line 3: 4 fields, but the header \(line 1\) has 5"),
    ("a long row", edited(4, "0.02,0.12,0.22,0.11,0.21,9"), FE, r"log\.csv: line 4: 6 fields, but the header \(line 1\) has 5"),
    ("empty cell", edited(3, "0.01,,0.21,0.1,0.2"), FE, r"log\.csv: line 3, column 'command_1': empty cell, expected an angle \(rad\)"),
    ("NaN cell", edited(4, "0.02,0.12,0.22,nan,0.21"), FE, r"log\.csv: line 4, column 'measured_1': 'nan' is not a finite number"),
    ("inf cell", edited(4, "0.02,0.12,0.22,0.11,-inf"), FE, r"log\.csv: line 4, column 'measured_2': '-inf' is not a finite number"),
    ("non-numeric cell", edited(5, "0.03,0.13,abc,0.12,0.22"), FE, r"log\.csv: line 5, column 'command_2': 'abc' is not a number, expected an angle \(rad\)"),
    ("non-numeric cell in degrees", edited(5, "0.03,0.13,abc,0.12,0.22", degrees=True), FE, r"'abc' is not a number, expected an angle \(deg\)"),
    ("non-numeric time", edited(2, "zero,0.1,0.2,0.1,0.2"), FE, r"log\.csv: line 2, column 'time': 'zero' is not a number, expected a time \(s\)"),
    (
        "a mapped column's cell",
        edited(3, "0.01,0.11,x,0.1,0.2", columns={"command": ["command_1", "command_2"]}),
        FE,
        r"line 3, column 'command_2': 'x' is not a number",
    ),
    (
        "a renamed column's cell",
        csv_log(GOOD.replace("command_", "cmd").replace("0.22,0.11", "0.22,oops"), columns={"command": "cmd{}"}),
        FE,
        r"line 4, column 'measured_1': 'oops'",
    ),
    (
        "line numbers count blank lines",
        csv_log(GOOD.replace("\n0.02", "\n\n\n0.02").replace("0.13,0.23", "0.13,?")),
        FE,
        r"log\.csv: line 7, column 'command_2': '\?' is not a number",
    ),
    # ------------------------------------------------------------------------ the time column
    (
        "duplicated time",
        edited(4, "0.01,0.12,0.22,0.11,0.21"),
        FE,
        r"log\.csv: line 4, column 'time': 0\.01 s repeats the time of the row before \(a duplicated row\?\)",
    ),
    ("time going back", edited(4, "0.005,0.12,0.22,0.11,0.21"), FE, r"log\.csv: line 4, column 'time': 0\.005 s is before the time of the row before, 0\.01 s"),
    (
        "a gap",
        edited(5, "0.05,0.13,0.23,0.12,0.22"),
        FE,
        r"log\.csv: line 5, column 'time': 0\.05 s comes 0\.03 s after the row before, 3 periods of 0\.01 s: a gap \(about 2 missing rows\)",
    ),
    (
        "jitter",
        edited(4, "0.0204,0.12,0.22,0.11,0.21"),
        FE,
        r"log\.csv: line 4, column 'time': 0\.0204 s is \+0\.000\d+ s off the uniform grid .* more than jitter = 0\.01 of the period",
    ),
    ("jitter, tighter tolerance", edited(4, "0.02005,0.12,0.22,0.11,0.21", jitter=0.001), FE, r"line 4, column 'time': .* more than jitter = 0\.001"),
    (
        "mapped time jitter",
        csv_log(GOOD.replace("time", "t").replace("0.02,", "0.0204,"), columns={"time": "t"}),
        FE,
        r"line 4, column 't' \(time\): 0\.0204 s",
    ),
    # ------------------------------------------------------------------------ Parquet cells
    ("parquet null", parquet_log(setitem("measured_1", 2, None)), FE, r"log\.parquet: row 3, column 'measured_1': empty cell \(null\)"),
    ("parquet NaN", parquet_log(setitem("command_2", 1, float("nan"))), FE, r"log\.parquet: row 2, column 'command_2': nan is not a finite number"),
    ("parquet text", parquet_log(retype("command_1", ["0.1", "0.2", "x", "0.3"])), FE, r"log\.parquet: row 3, column 'command_1': 'x' is not a number"),
    (
        "parquet booleans",
        parquet_log(retype("command_1", [True, False, True, False])),
        FE,
        r"log\.parquet: column 'command_1' holds bool values, expected numbers",
    ),
    ("parquet duplicated time", parquet_log(setitem("time", 2, 0.01)), FE, r"log\.parquet: row 3, column 'time': 0\.01 s repeats the time"),
    ("parquet missing column", parquet_log(lambda c: {k: v for k, v in c.items() if k != "measured_2"}), FE, r"log\.parquet: no column 'measured_2'"),
    # ------------------------------------------------------------------------ arguments
    (
        "columns unknown key",
        csv_log(GOOD, columns={"commands": "cmd_{}"}),
        ValueError,
        r"columns: unknown key 'commands'; expected one of: time, .*command \(a pattern",
    ),
    (
        "columns pattern without {}",
        csv_log(GOOD, columns={"command": "cmd"}),
        ValueError,
        r"columns\['command'\]: expected a pattern with one \{\} for the joint number",
    ),
    ("columns not a dict", csv_log(GOOD, columns="time=t"), TypeError, r"columns: expected a dict .* got str"),
    ("columns name not a str", csv_log(GOOD, columns={"time": 3}), TypeError, r"columns\['time'\]: expected a column name \(a non-empty str\), got 3"),
    (
        "columns list of the wrong length",
        csv_log(GOOD, n_joints=2, columns={"command": ["command_1"]}),
        ValueError,
        r"columns\['command'\]: expected 2 names, one per joint, got 1",
    ),
    (
        "columns override beyond the joints",
        csv_log(GOOD, n_joints=2, columns={"measured_3": "x"}),
        ValueError,
        r"columns\['measured_3'\]: names joint 3, but there are 2 joints",
    ),
    (
        "columns name one column twice",
        csv_log(GOOD, columns={"measured": "command_{}"}),
        ValueError,
        r"columns: command_1 and measured_1 both name the column 'command_1'",
    ),
    ("jitter too large", csv_log(GOOD, jitter=0.5), ValueError, r"jitter: expected a share of the period in \[0, 0\.5\)"),
    ("degrees not a bool", csv_log(GOOD, degrees=1), TypeError, r"degrees: expected True or False, got 1"),
    ("n_joints zero", csv_log(GOOD, n_joints=0), ValueError, r"n_joints: expected an integer >= 1, got 0"),
    ("path not a path", lambda p: (pl.io.read_log, (3,), {}), TypeError, r"path: expected a file name \(str or path\), got int"),
    # ------------------------------------------------------------------------ path files
    (
        "path of neither kind",
        csv_path("time,a,b\n0,1,2\n0.01,1,2\n"),
        FE,
        r"path\.csv: expected a joint path \('time', 'q_1' \.\.\) or a Cartesian path \('time', 'x', 'y', 'z'\)",
    ),
    (
        "path of both kinds",
        csv_path("time,q_1,x,y,z\n0,1,1,0,1\n0.01,1,1,0,1\n"),
        FE,
        r"path\.csv: has joint \('q_1' \.\.\) and Cartesian .* pass kind='joint' or kind='cartesian'",
    ),
    ("joint path NaN", csv_path("time,q_1,q_2\n0,1,2\n0.01,1,nan\n0.02,1,2\n"), FE, r"path\.csv: line 3, column 'q_2': 'nan' is not a finite number"),
    ("joint path gap", csv_path("time,q_1\n0,1\n0.01,1\n0.02,1\n0.05,1\n"), FE, r"path\.csv: line 5, column 'time': .* a gap"),
    ("joint path one row", csv_path("time,q_1\n0,1\n"), FE, r"path\.csv: 1 data row, expected at least 2"),
    (
        "cartesian partial quaternion",
        csv_path("time,x,y,z,qw,qx\n0,1,0,1,1,0\n0.01,1,0,1,1,0\n"),
        FE,
        r"path\.csv: no column 'qy'; the file's columns are .*; a Cartesian path has all four of qw, qx, qy, qz or none",
    ),
    (
        "cartesian non-unit quaternion",
        csv_path(CART.replace("0.7071068,0.7071068", "0.7,0.8")),
        FE,
        r"path\.csv: line 4, column 'qw': the quaternion \(0\.7, 0\.8, 0, 0\) has norm 1\.06301, expected a unit quaternion",
    ),
    ("cartesian missing z", csv_path("time,x,y\n0,1,0\n0.01,1,0\n", kind="cartesian"), FE, r"path\.csv: no column 'z'"),
    ("cartesian in degrees", csv_path(CART, degrees=True), ValueError, r"degrees: applies to joint paths .* read as a Cartesian path"),
    ("cartesian with its own orientation and another", csv_path(CART, orientation="upside"), ValueError, r"orientation: .* has its own orientations"),
    ("cartesian text cell", csv_path(CART.replace("1.01", "1,01")), FE, r"path\.csv: line 3: 9 fields, but the header \(line 1\) has 8"),
    ("path kind unknown", csv_path(CART, kind="tcp"), ValueError, r"kind: expected 'joint', 'cartesian' or None"),
    ("path q0 without kinematics", csv_path(CART, q0=np.zeros(6)), ValueError, r"q0: chooses the branch of the inverse kinematics; pass kinematics= too"),
    ("path dt zero", lambda p: (pl.io.read_path, (p / "x.csv",), {"dt": 0.0}), ValueError, r"dt: expected a finite number > 0, got 0\.0"),
    (
        "path out of reach",
        csv_path(CART.replace("1.02,0,1", "9.0,0,1"), kinematics=pl.kinematics.manutec_r3_kinematics()),
        pl.LimitError,
        r"path\.csv: .*sample \d+.* \(samples counted at dt = 0\.01 s\)",
    ),
    # ------------------------------------------------------------------------ command files
    ("commands exist", existing(), FileExistsError, r"path: '.*u\.csv' exists; pass overwrite=True to replace it"),
    ("commands folder missing", commands(name="no/such/u.csv"), FileNotFoundError, r"path: the folder '.*no/such' of '.*u\.csv' does not exist"),
    ("commands folder a file", under_a_file(), NotADirectoryError, r"path: '.*keep\.txt' is a file, not a folder, so '.*keep\.txt/u\.csv' cannot be written"),
    ("commands suffix", commands(name="u.json"), ValueError, r"path: expected a file ending in \.csv, \.parquet, \.pq"),
    ("commands NaN", commands((np.array([[0.0, 0.0], [np.nan, 0.0], [0.0, 0.0]]),)), pl.NonFiniteError, r"commands: sample 1, joint 0 is nan"),
    ("commands one row", commands((np.zeros((1, 2)),)), pl.ShapeError, r"commands: expected at least 2 samples \(rows\), got 1"),
    ("commands at another period", commands((pl.TimeSeries(np.zeros((3, 2)), 0.02),)), pl.PeriodError, r"commands: sampled every 0\.02 s, but dt is 0\.01 s"),
    (
        "commands outside the limits",
        commands((np.array([[0.0, 0.0], [0.005, 0.0], [0.02, 0.0]]),), limits=LIMITS2),
        pl.LimitError,
        r"commands: the speed from sample 1 to 2 on joint 0",
    ),
    ("commands limits not limits", commands(limits=(1, 2)), TypeError, r"limits: expected a pathlearn.JointLimits, got tuple"),
    ("commands overwrite not a bool", commands(overwrite="yes"), TypeError, r"overwrite: expected True or False, got 'yes'"),
    (
        "check_output exists",
        lambda p: (pl.io.check_output, ((p / "x.parquet"),), {}) if (p / "x.parquet").write_text("x") else None,
        FileExistsError,
        r"x\.parquet' exists; pass overwrite=True",
    ),
    ("check_output a folder", lambda p: (pl.io.check_output, (p,), {"overwrite": True}), ValueError, r"path: expected a file ending in \.csv"),
    (
        "check_output folder named .csv",
        lambda p: (pl.io.check_output, (p / "d.csv",), {}) if (p / "d.csv").mkdir() is None else None,
        IsADirectoryError,
        r"path: '.*d\.csv' is a folder",
    ),
    (
        "parse_columns without =",
        lambda p: (pl.io.parse_columns, ("time=t,command",), {}),
        ValueError,
        r"columns: expected items key=name separated by commas .* got 'command'",
    ),
    ("parse_columns twice", lambda p: (pl.io.parse_columns, ("time=t,time=s",), {}), ValueError, r"columns: the key 'time' is given twice"),
    ("parse_columns empty", lambda p: (pl.io.parse_columns, (" , ",), {}), ValueError, r"columns: expected items key=name"),
    ("log run not a run", lambda p: (pl.io.write_log, (p / "log.csv", np.zeros((3, 2))), {}), TypeError, r"run: expected a pathlearn.Run, got ndarray"),
]


@pytest.mark.parametrize(("make", "exception", "match"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input(tmp_path, make, exception, match):
    fn, args, kwargs = make(tmp_path)
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    with pytest.raises(exception, match=match) as info:
        fn(*args, **kwargs)
    if exception is FE:
        assert str(info.value).startswith(str(args[0])), "a file's error names the file first"
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before, "files are left as they were"


def test_the_case_ids_are_unique():
    ids = [c[0] for c in CASES]
    assert len(ids) == len(set(ids))
    assert all(re.compile(c[3]) for c in CASES)
