"""``pathlearn evaluate``: a log against its path gives pl.metrics.path_errors' table, and figures."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import pathlearn as pl

from .conftest import in_degrees
from .test_apply import DT, write_path


@pytest.fixture
def recorded(robot_file, tmp_path):
    path, q = write_path(tmp_path / "path.csv", DT)
    run = pl.load_robot(robot_file).execute(q)
    return path, q, pl.io.write_log(tmp_path / "log.csv", run), run


def test_prints_the_table_of_path_errors(cli, robot_file, recorded):
    path, q, log, run = recorded
    code, out, _ = cli("evaluate", log, "--path", path, "--robot", robot_file)
    assert code == 0
    robot = pl.load_robot(robot_file)
    errors = pl.metrics.path_errors(robot.kinematics, q, run.measured)
    rows = {line.split()[0]: [float(v) for v in line.split()[1:]] for line in out.splitlines() if line.startswith("  ") and len(line.split()) == 3}
    mean, worst = errors.table("mean"), errors.table("max")
    assert set(rows) == set(mean)
    for key, (m, x) in rows.items():
        assert m == pytest.approx(mean[key], abs=5e-4) and x == pytest.approx(worst[key], abs=5e-4)
    assert mean["pose_mm"] > 0.1  # without learning the r3 lags: a visible error


def test_out_writes_json_and_figures_and_refuses_to_overwrite(cli, refused, robot_file, recorded, tmp_path):
    path, q, log, run = recorded
    out = tmp_path / "eval"
    assert cli("evaluate", log, "--path", path, "--robot", robot_file, "--out", out)[0] == 0
    numbers = json.loads((out / "errors.json").read_text())
    expected = pl.metrics.path_errors(pl.load_robot(robot_file).kinematics, q, run.measured).table()
    assert numbers["mean"] == pytest.approx(expected, rel=1e-12)
    for name in ("projection.png", "pose_error.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "holds errors.json, projection.png, pose_error.png; use --force" in refused("evaluate", log, "--path", path, "--robot", robot_file, "--out", out)
    assert cli("evaluate", log, "--path", path, "--robot", robot_file, "--out", out, "--force")[0] == 0


def test_a_log_and_a_path_in_degrees_give_the_same_table(cli, robot_file, recorded, tmp_path):
    path, _, log, run = recorded
    degrees = pl.io.write_log(tmp_path / "deg.csv", run, degrees=True)
    code, rad_out, _ = cli("evaluate", log, "--path", path, "--robot", robot_file)
    assert code == 0
    code, deg_out, err = cli("evaluate", degrees, "--path", in_degrees(path, tmp_path / "path_deg.csv"), "--robot", robot_file, "--degrees")
    assert code == 0, err
    table = lambda out: [line.split() for line in out.splitlines() if line.startswith("  ") and len(line.split()) == 3]  # noqa: E731
    assert table(deg_out) == table(rad_out)


def test_evaluate_does_not_import_pyplot(robot_file, recorded, tmp_path):
    path, _, log, _ = recorded
    code = "import sys, pathlearn.cli as c; c.main(sys.argv[1:]); print('matplotlib.pyplot' in sys.modules)"
    argv = ["evaluate", str(log), "--path", str(path), "--robot", str(robot_file), "--out", str(tmp_path / "e")]
    done = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, check=True)
    assert done.stdout.splitlines()[-1] == "False"


def test_bad_inputs_are_one_line_errors(cli, refused, robot_file, recorded, tmp_path):
    path, q, log, run = recorded
    assert "log: no such file" in refused("evaluate", tmp_path / "none.csv", "--path", path, "--robot", robot_file)
    assert "--path: no such file" in refused("evaluate", log, "--path", tmp_path / "none.csv", "--robot", robot_file)
    short, _ = write_path(tmp_path / "short.csv", DT, duration=1.0)
    assert "--path: " in refused("evaluate", log, "--path", short, "--robot", robot_file)
    slow = pl.io.write_log(tmp_path / "slow.csv", pl.Run(dt=2 * DT, command=run.command[::2], measured=run.measured[::2]))
    assert "rows every 16 ms, the robot's period is 8 ms" in refused("evaluate", slow, "--path", path, "--robot", robot_file)
    (tmp_path / "file").write_text("")
    assert "--out: " in refused("evaluate", log, "--path", path, "--robot", robot_file, "--out", tmp_path / "file" / "x")
    degrees = pl.io.write_log(tmp_path / "degrees.csv", run, degrees=True)
    err = refused("evaluate", degrees, "--path", path, "--robot", robot_file)
    assert f"{degrees}: data row 1, column measured_2 is 19.99" in err  # the home's 20 degrees, less the arm's sag
    assert f"rad, more than 0.05 rad outside the position limits [-2.35619, 2.35619] rad of joint 2 of {robot_file}" in err
    assert err.rstrip().endswith("in degrees the log's angles would be within them: if it is in degrees, use --degrees")
    assert cli("evaluate", degrees, "--path", path, "--robot", robot_file, "--degrees")[0] == 0
    five = pl.io.write_log(tmp_path / "five.csv", pl.Run(dt=DT, command=run.command[:, :5], measured=run.measured[:, :5]))
    assert f"{five}: 5 joints (measured_1 ..), the robot of {robot_file} has 6" in refused("evaluate", five, "--path", path, "--robot", robot_file)


def test_help_ends_with_an_example(help_text):
    lines = help_text("evaluate").rstrip().splitlines()
    assert lines[-2] == "example:" and lines[-1].startswith("  pathlearn evaluate log.csv --path")
