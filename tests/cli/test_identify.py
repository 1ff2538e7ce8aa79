"""``pathlearn identify``: a log recorded on the robot gives the model pl.identify gives."""

from __future__ import annotations

import re

import numpy as np
import pytest

import pathlearn as pl

from .conftest import read_commands


def assert_same_model(a, b, *, atol=0.0):
    assert (a.dt, a.command_dt, a.n_t, a.n_g) == (b.dt, b.command_dt, b.n_t, b.n_g)
    for ga, gb in zip(a.g, b.g):
        np.testing.assert_allclose(ga, gb, rtol=0, atol=atol)
    np.testing.assert_allclose(a.noise_std, b.noise_std, rtol=1e-9 if atol else 0, atol=atol)


@pytest.fixture
def recorded(cli, robot_file, tmp_path):
    """excitation -> executed on the sim -> write_log: the log file and the Run it holds."""
    motion = tmp_path / "motion.csv"
    assert cli("excitation", "--robot", robot_file, "-o", motion, "--period", "0.016")[0] == 0
    robot = pl.load_robot(robot_file)
    run = robot.execute(read_commands(motion)[:, 1:])
    log = pl.io.write_log(tmp_path / "log.csv", run)
    return log, run


def test_the_round_trip_gives_the_model_of_pl_identify(cli, recorded, tmp_path):
    log, run = recorded
    code, out, _ = cli("identify", log, "-o", tmp_path / "model", "--period", "0.016")
    assert code == 0 and "joint 6: dead time n_t =" in out
    assert "rows of 6 joints every 8 ms; model at 16 ms from every 2nd row" in out  # the rows it uses
    model = pl.JointModels.load(tmp_path / "model.npz")  # .npz appended
    assert_same_model(model, pl.identify(run.command, run.measured, period=0.016))
    assert model.dt == 0.016 and model.command_dt == 0.008


def test_a_log_in_degrees_with_other_column_names_gives_the_same_model(cli, recorded, tmp_path):
    log, run = recorded
    other = pl.io.write_log(tmp_path / "other.csv", run, degrees=True, columns={"time": "t", "command": "cmd_{}", "measured": "act_{}"})
    assert cli("identify", log, "-o", tmp_path / "a.npz", "--period", "0.016")[0] == 0
    spec = "time=t, command=cmd_{}, measured=act_{}"
    assert cli("identify", other, "-o", tmp_path / "b.npz", "--period", "0.016", "--degrees", "--columns", spec)[0] == 0
    assert_same_model(pl.JointModels.load(tmp_path / "b.npz"), pl.JointModels.load(tmp_path / "a.npz"), atol=1e-9)


def test_nothing_is_overwritten_without_force(cli, refused, recorded, tmp_path):
    log, _ = recorded
    out = tmp_path / "model.npz"
    out.write_bytes(b"mine")
    assert "-o: " in refused("identify", log, "-o", tmp_path / "model") and out.read_bytes() == b"mine"
    assert cli("identify", log, "-o", out, "--force", "--period", "0.016")[0] == 0
    pl.JointModels.load(out)


def test_orders_given_on_the_command_line(cli, recorded, tmp_path):
    log, run = recorded
    code, out, err = cli("identify", log, "-o", tmp_path / "m.npz", "--period", "0.016", "--n-g", "5", "--n-t", "2")
    assert code == 0 and err == ""
    model = pl.JointModels.load(tmp_path / "m.npz")
    assert model.n_g == (5,) * 6 and model.n_t == (2,) * 6
    assert out.count("dead time n_t = 2, taps n_g = 5,") == 6
    assert_same_model(model, pl.identify(run.command, run.measured, period=0.016, n_g=5, n_t=2))


def test_the_top_of_a_search_is_one_warning_line_naming_the_flag(cli, recorded, tmp_path):
    log, run = recorded
    code, _, err = cli("identify", log, "-o", tmp_path / "m.npz", "--period", "0.016", "--max-n-g", "3", "--max-n-t", "1")
    assert code == 0
    with pytest.warns(UserWarning) as caught:
        expected = pl.identify(run.command, run.measured, period=0.016, max_n_g=3, max_n_t=1)
    assert_same_model(pl.JointModels.load(tmp_path / "m.npz"), expected)
    assert {s.n_g_candidates for s in expected.selection} == {(1, 2, 3)} and {s.n_t_candidates for s in expected.selection} == {(0, 1)}
    lines = err.splitlines()
    assert len(lines) == len(caught) >= 1 and all(line.startswith("pathlearn: warning: joint") for line in lines), err
    for warning, line in zip(caught, lines):  # the library's joints (from 0) told from 1, its arguments as flags
        library = str(warning.message)
        joints = [int(j) + 1 for j in library.split("[", 1)[1].split("]", 1)[0].split(",")]
        what = "n_g = 3" if "n_g = 3" in library else "n_t = 1"
        flag = "--max-n-g 3" if what == "n_g = 3" else "--max-n-t 1"
        assert line.startswith(
            f"pathlearn: warning: joint{'s' if len(joints) > 1 else ''} {', '.join(map(str, joints))} chose {what}, the top of the search ({flag}): "
        )


@pytest.mark.parametrize(
    "argv, message",
    [
        (("--n-g", "0"), "--n-g: expected an integer >= 1, got 0"),
        (("--n-g", "-3"), "--n-g: expected an integer >= 1, got -3"),
        (("--n-t", "-1"), "--n-t: expected an integer >= 0, got -1"),
        (("--max-n-g", "0"), "--max-n-g: expected an integer >= 1, got 0"),
        (("--max-n-t", "-1"), "--max-n-t: expected an integer >= 0, got -1"),
        (("--n-g", "4", "--max-n-g", "6"), "--max-n-g: bounds the search of n_g, but --n-g fixes it; give one of them"),
        (("--n-t", "1", "--max-n-t", "3"), "--max-n-t: bounds the search of n_t, but --n-t fixes it"),
        (("--max-n-g", "500"), "log.csv: too few samples for the model order: .*; record a longer log, or search smaller orders \\(--max-n-t, --max-n-g\\)"),
        (("--period", "0.012"), "--period: expected a positive integer multiple of the log period 0.008 s, got 0.012 s"),
    ],
)
def test_bad_orders_name_their_flag(refused, recorded, tmp_path, argv, message):
    log, _ = recorded
    err = refused("identify", log, "-o", tmp_path / "m.npz", *argv)
    assert re.search(message, err), err
    assert not (tmp_path / "m.npz").exists()


def test_a_dead_time_of_zero_may_be_given(cli, recorded, tmp_path):
    log, _ = recorded
    assert cli("identify", log, "-o", tmp_path / "m.npz", "--period", "0.016", "--n-t", "0", "--max-n-g", "4")[0] == 0
    assert pl.JointModels.load(tmp_path / "m.npz").n_t == (0,) * 6


def write_csv(path, header, rows):
    path.write_text("\n".join([",".join(header), *(",".join(repr(v) for v in row) for row in rows)]) + "\n")
    return path


def test_bad_inputs_are_one_line_errors(refused, recorded, tmp_path):
    log, _ = recorded
    assert "log: no such file" in refused("identify", tmp_path / "none.csv", "-o", tmp_path / "m.npz")
    assert "--columns: expected items key=name" in refused("identify", log, "-o", tmp_path / "m.npz", "--columns", "time")
    short = write_csv(tmp_path / "short.csv", ["t", "command_1", "measured_1"], [[0.0, 0.1, 0.1], [0.008, 0.1, 0.1]])
    assert "short.csv" in refused("identify", short, "-o", tmp_path / "m.npz")  # no time column
    gap = write_csv(tmp_path / "gap.csv", ["time", "command_1", "measured_1"], [[0.0, 0.1, 0.1], [0.008, 0.1, 0.1], [0.032, 0.1, 0.1]])
    assert "gap.csv" in refused("identify", gap, "-o", tmp_path / "m.npz")
    assert "-o: " in refused("identify", log, "-o", tmp_path / "no" / "m.npz")
    assert not (tmp_path / "m.npz").exists()


def test_a_log_the_model_cannot_be_estimated_from_names_the_joint_from_1(refused, recorded, tmp_path):
    _, run = recorded
    measured = np.array(run.measured)
    measured[:, 1] *= 1e200  # far beyond any angle: the estimate is not finite
    big = pl.io.write_log(tmp_path / "big.csv", pl.Run(dt=run.dt, command=run.command, measured=measured))
    assert refused("identify", big, "-o", tmp_path / "m.npz", "--period", "0.016") == (
        f"pathlearn: error: {big}: the model of joint 2 could not be estimated (its impulse response came out nan); "
        "check that command_2 and measured_2 hold angles of the same unit and a plausible size\n"
    )
    command = np.array(run.command)
    command[:, 2] = command[0, 2]
    flat = pl.io.write_log(tmp_path / "flat.csv", pl.Run(dt=run.dt, command=command, measured=run.measured))
    err = refused("identify", flat, "-o", tmp_path / "m.npz")
    assert err.startswith(f"pathlearn: error: {flat}: joint 3 is commanded a constant ") and err.endswith("excitation is missing\n")
    measured = np.array(run.measured)
    measured[:, 0] = 0.0
    still = pl.io.write_log(tmp_path / "still.csv", pl.Run(dt=run.dt, command=run.command, measured=measured))
    assert (
        refused("identify", still, "-o", tmp_path / "m.npz")
        == f"pathlearn: error: {still}: joint 1 never moved (constant measurement 0 rad): excitation is missing\n"
    )


def test_columns_are_told_as_the_flag(refused, recorded, tmp_path):
    log, run = recorded
    other = pl.io.write_log(tmp_path / "other.csv", run, columns={"command": "cmd_{}", "measured": "act_{}"})
    err = refused("identify", other, "-o", tmp_path / "m.npz")
    assert err.endswith("; name the file's columns with --columns, e.g. --columns 'time=t,command=cmd_{},measured=act_{}'\n") and "columns=" not in err
    err = refused("identify", other, "-o", tmp_path / "m.npz", "--columns", "foo=bar")
    assert err.startswith("pathlearn: error: --columns: unknown key 'foo'; expected one of: time, ")
    err = refused("identify", other, "-o", tmp_path / "m.npz", "--columns", "command=a||b")
    assert err.startswith("pathlearn: error: --columns['command'][1]: expected a column name")


def test_help_ends_with_an_example(help_text):
    lines = help_text("identify").rstrip().splitlines()
    assert lines[-2] == "example:" and lines[-1].startswith("  pathlearn identify log.csv")
