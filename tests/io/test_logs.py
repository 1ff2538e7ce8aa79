"""Logs: a Run written and read back is the same Run (CSV and Parquet); a user's own file
(degrees, other names, a time offset, jitter) gives the same Run and the same identified model."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pathlearn as pl

FIELDS = ("command", "measured", "true", "wrench", "received", "latency", "late", "missed", "sequence")


def assert_same_run(a: pl.Run, b: pl.Run):
    assert a.dt == b.dt
    for field in FIELDS:
        x, y = getattr(a, field), getattr(b, field)
        assert (x is None) == (y is None), field
        if x is not None:
            assert x.dtype == y.dtype, field
            np.testing.assert_array_equal(x, y, err_msg=field)
            assert y.dt == b.dt


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_simulated_run_round_trips_exactly(tmp_path, r3_run, suffix):
    path = pl.io.write_log(tmp_path / f"log{suffix}", r3_run)
    assert path == tmp_path / f"log{suffix}"
    back = pl.io.read_log(path)
    assert_same_run(back, r3_run)
    assert back.wrench is None and back.received is None


@pytest.mark.parametrize("suffix", [".csv", ".pq"])
def test_every_per_row_field_round_trips_exactly(tmp_path, full_run, suffix):
    back = pl.io.read_log(pl.io.write_log(tmp_path / f"log{suffix}", full_run))
    assert_same_run(back, full_run)


def test_the_csv_layout_is_the_documented_one(tmp_path, full_run):
    path = pl.io.write_log(tmp_path / "log.csv", full_run)
    header, first = path.read_text().splitlines()[:2]
    joints = [f"{g}_{i}" for g in ("command", "measured", "true") for i in range(1, 7)]
    cycle = ["received", "latency", "late", "missed", "sequence"]
    assert header.split(",") == ["time", *joints, "force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z", *cycle]
    cells = first.split(",")
    assert cells[0] == "0.0" and float(cells[1]) == full_run.command[0, 0]
    assert cells[-3] in ("0", "1") and cells[-1] == "1000"  # booleans as 0/1, counts as integers


@settings(max_examples=25, deadline=None)
@given(
    dt=st.floats(1e-4, 0.1, allow_nan=False),
    values=st.lists(st.floats(-10.0, 10.0, allow_nan=False, allow_subnormal=True), min_size=4, max_size=40),
)
def test_any_period_and_values_read_back_bit_for_bit(tmp_path_factory, dt, values):
    n = len(values) // 2
    q = np.array(values[: 2 * n]).reshape(n, 2)
    run = pl.Run(dt=dt, command=q, measured=-q)
    folder = tmp_path_factory.mktemp("prop")
    for suffix in (".csv", ".parquet"):
        assert_same_run(pl.io.read_log(pl.io.write_log(folder / f"log{suffix}", run)), run)


def test_writing_refuses_to_overwrite_unless_asked(tmp_path, r3_run, full_run):
    path = pl.io.write_log(tmp_path / "log.csv", r3_run)
    before = path.read_bytes()
    with pytest.raises(FileExistsError, match=r"log\.csv' exists; pass overwrite=True"):
        pl.io.write_log(path, full_run)
    assert path.read_bytes() == before
    pl.io.write_log(path, full_run, overwrite=True)
    assert_same_run(pl.io.read_log(path), full_run)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv"]  # no temporary left behind


def test_degrees_and_columns_on_writing(tmp_path, r3_run):
    columns = {"time": "t", "command": "cmd_a{}", "measured": "act_a{}", "true": "link_{}"}
    path = pl.io.write_log(tmp_path / "deg.csv", r3_run, degrees=True, columns=columns)
    assert path.read_text().startswith("t,cmd_a1,")
    back = pl.io.read_log(path, degrees=True, columns=columns)
    np.testing.assert_allclose(back.command, r3_run.command, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(back.true, r3_run.true, rtol=1e-15, atol=1e-15)


def _users_file(write_csv, tmp_path, run, *, start=12.5, jitter=None, delimiter=","):
    """The run as a user's controller might log it: degrees, its own names and column order,
    an extra column, a time offset, time stamps rounded to the microsecond (and some jitter)."""
    n = run.n_samples
    t = start + np.arange(n) * run.dt
    if jitter is not None:
        t = t + jitter * run.dt * np.sin(np.arange(n))
    header = ["t", "status"] + [f"act_a{i}" for i in range(1, 7)] + [f"cmd_a{i}" for i in range(1, 7)]
    rows = [[f"{t[k]:.6f}", "ok", *np.degrees(run.measured[k]), *np.degrees(run.command[k])] for k in range(n)]
    return write_csv(tmp_path / "users.csv", header, rows, delimiter=delimiter)


COLUMN_FORMS = {
    "patterns": {"time": "t", "command": "cmd_a{}", "measured": "act_a{}"},
    "lists": {"time": "t", "command": [f"cmd_a{i}" for i in range(1, 7)], "measured": [f"act_a{i}" for i in range(1, 7)]},
    "one by one": {"time": "t", **{f"command_{i}": f"cmd_a{i}" for i in range(1, 7)}, **{f"measured_{i}": f"act_a{i}" for i in range(1, 7)}},
    "command line": pl.io.parse_columns("time=t, command=cmd_a{}, measured=act_a1|act_a2|act_a3|act_a4|act_a5|act_a6"),
}


@pytest.mark.parametrize("form", COLUMN_FORMS)
def test_a_users_csv_in_degrees_gives_the_same_run(write_csv, tmp_path, r3_run, form):
    path = _users_file(write_csv, tmp_path, r3_run)
    run = pl.io.read_log(path, degrees=True, columns=COLUMN_FORMS[form])
    assert run.dt == r3_run.dt and run.true is None
    np.testing.assert_allclose(run.command, r3_run.command, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(run.measured, r3_run.measured, rtol=1e-15, atol=1e-15)


def test_a_users_csv_in_degrees_gives_the_same_model(write_csv, tmp_path, r3_run):
    mine = pl.io.read_log(pl.io.write_log(tmp_path / "log.csv", r3_run))
    users = pl.io.read_log(_users_file(write_csv, tmp_path, r3_run, delimiter=";"), degrees=True, columns=COLUMN_FORMS["patterns"])
    a = pl.identify(mine.command, mine.measured, dt=mine.dt, period=0.016)
    b = pl.identify(users.command, users.measured, dt=users.dt, period=0.016)
    assert a.n_t == b.n_t and [g.size for g in a.g] == [g.size for g in b.g]
    for ga, gb in zip(a.g, b.g):
        np.testing.assert_allclose(gb, ga, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.noise_std, a.noise_std, rtol=1e-6)


def test_jitter_within_the_tolerance_is_accepted_and_the_period_is_the_grids(write_csv, tmp_path, r3_run):
    run = pl.io.read_log(_users_file(write_csv, tmp_path, r3_run, jitter=0.009), degrees=True, columns=COLUMN_FORMS["patterns"])
    assert run.dt == pytest.approx(0.008, rel=1e-6)
    with pytest.raises(pl.FormatError, match=r"users\.csv: line \d+, column 't' \(time\): .* off the uniform grid .* more than jitter = 0\.005"):
        pl.io.read_log(tmp_path / "users.csv", degrees=True, columns=COLUMN_FORMS["patterns"], jitter=0.005)


def test_n_joints_reads_the_first_joints(tmp_path, r3_run):
    path = pl.io.write_log(tmp_path / "log.csv", r3_run)
    run = pl.io.read_log(path, n_joints=2)
    assert run.n_joints == 2
    np.testing.assert_array_equal(run.command, r3_run.command[:, :2])
    np.testing.assert_array_equal(run.true, r3_run.true[:, :2])


def test_blank_lines_and_a_byte_order_mark_are_taken_as_a_user_sees_them(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("\ufefftime,command_1,measured_1\n0,0,0\n\n0.01,1,1\n0.02,x,2\n", encoding="utf-8")
    with pytest.raises(pl.FormatError, match=r"log\.csv: line 5, column 'command_1': 'x' is not a number"):
        pl.io.read_log(path)


def test_reading_leaves_the_file_and_the_arguments_as_they_were(tmp_path, r3_run):
    path = pl.io.write_log(tmp_path / "log.csv", r3_run)
    before = path.read_bytes()
    columns = {"command": ["command_1", "command_2"], "measured": "measured_{}"}
    copy = {k: list(v) if isinstance(v, list) else v for k, v in columns.items()}
    run = pl.io.read_log(path, columns=columns)
    assert run.n_joints == 2 and path.read_bytes() == before and columns == copy


def test_parse_columns_reads_the_command_lines_form():
    assert pl.io.parse_columns("time=t, command=cmd_a{} ,measured=a|b,true_2=link2") == {
        "time": "t",
        "command": "cmd_a{}",
        "measured": ["a", "b"],
        "true_2": "link2",
    }


def test_check_output_is_the_writers_check(tmp_path):
    assert pl.io.check_output(tmp_path / "u.csv") == tmp_path / "u.csv"
    (tmp_path / "u.csv").write_text("x")
    assert pl.io.check_output(str(tmp_path / "u.csv"), overwrite=True) == tmp_path / "u.csv"


def test_parquet_without_pyarrow_says_what_to_install(tmp_path, without):
    pl.io.write_log(tmp_path / "log.parquet", pl.Run(dt=0.008, command=np.zeros((3, 2)), measured=np.zeros((3, 2))))
    without("pyarrow")
    hint = r'Parquet files need pyarrow: pip install "pathlearn\[parquet\]" \(or pip install pyarrow\), or use a .csv file'
    with pytest.raises(ImportError, match=hint):  # writing: the hint, not "No module named 'pyarrow'"
        pl.io.write_commands(tmp_path / "c.parquet", np.zeros((3, 2)), 0.008)
    with pytest.raises(ImportError, match=hint):
        pl.io.read_log(tmp_path / "log.parquet")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.parquet"]
