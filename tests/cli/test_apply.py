"""``pathlearn apply``: a fitted filter's commands for a new path, brought within the robot's limits."""

from __future__ import annotations

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.cli._common import note
from pathlearn.learning import within_limits

from .conftest import in_degrees, read_commands

DT = 0.008


def write_path(path, dt, *, duration=2.0, amplitude=0.3):
    """A joint path from the r3's home, rest to rest, sampled every ``dt``: ``time, q_1..q_6`` (rad)."""
    t = np.arange(0.0, duration + dt / 2, dt)
    q = pl.sim.ManutecR3().home + amplitude * np.outer(1 - np.cos(np.pi * t / duration), [1, 1, 1, 1, -1, 1])
    rows = [",".join(repr(float(v)) for v in (tk, *qk)) for tk, qk in zip(t, q)]
    path.write_text("\n".join(["time," + ",".join(f"q_{i}" for i in range(1, 7)), *rows]) + "\n")
    return path, q


def write_ff(path, r, *, command_dt=DT):
    ff = pl.Feedforward.from_coefficients(np.tile(r, (6, 1)), n_t=[1] * 6, stride=2, command_dt=command_dt)
    return ff.save(path), ff


@pytest.fixture
def inputs(tmp_path):
    path, q = write_path(tmp_path / "newpath.csv", DT)
    ff_file, ff = write_ff(tmp_path / "ff.npz", [2.0, -1.0])
    return path, q, ff_file, ff


def test_commands_are_the_filters_within_the_limits(cli, robot_file, inputs, tmp_path):
    path, q, ff_file, ff = inputs
    out = tmp_path / "commands.csv"
    code, stdout, err = cli("apply", path, "--ff", ff_file, "--robot", robot_file, "-o", out)
    assert code == 0 and err == ""
    assert "joint path, 251 rows every 8 ms, already at the robot's period: not resampled" in stdout
    assert "within the limits as the filter gave them" in stdout
    table = read_commands(out)
    robot = pl.load_robot(robot_file)
    expected, notes = within_limits(q, ff.apply(pl.TimeSeries(q, DT)), robot.limits, DT)
    assert notes == ()
    np.testing.assert_array_equal(table[:, 1:], expected)
    np.testing.assert_array_equal(table[:, 0], np.arange(q.shape[0]) * DT)


def test_commands_beyond_the_limits_are_brought_inside_and_the_notes_printed(cli, robot_file, inputs, tmp_path):
    path, q, _, _ = inputs
    ff_file, ff = write_ff(tmp_path / "wild.npz", [400.0, -399.0])
    robot = pl.load_robot(robot_file)
    with pytest.raises(pl.LimitError):
        robot.limits.check(ff.apply(pl.TimeSeries(q, DT)), DT)
    out = tmp_path / "commands.csv"
    code, _, err = cli("apply", path, "--ff", ff_file, "--robot", robot_file, "-o", out)
    assert code == 0 and err.startswith("limits: correction reduced")
    table = read_commands(out)
    robot.limits.check(table[:, 1:], DT)
    expected, notes = within_limits(q, ff.apply(pl.TimeSeries(q, DT)), robot.limits, DT)
    assert notes and err == "".join(f"limits: {note(text, dt=DT)}\n" for text in notes)  # joints from 1, times in the file
    np.testing.assert_array_equal(table[:, 1:], expected)


def test_without_a_filter_the_commands_are_the_path_itself(cli, robot_file, inputs, tmp_path):
    path, q, _, _ = inputs
    out = tmp_path / "plain.csv"
    code, stdout, err = cli("apply", path, "--robot", robot_file, "-o", out)
    assert code == 0 and err == "" and "the path itself, without a filter" in stdout
    np.testing.assert_array_equal(read_commands(out)[:, 1:], q)


def test_degrees_in_degrees_out(cli, robot_file, inputs, tmp_path):
    path, q, ff_file, _ = inputs
    degrees = in_degrees(path, tmp_path / "deg.csv")
    assert cli("apply", path, "--ff", ff_file, "--robot", robot_file, "-o", tmp_path / "rad.csv")[0] == 0
    code, stdout, _ = cli("apply", degrees, "--ff", ff_file, "--robot", robot_file, "-o", tmp_path / "deg_out.csv", "--degrees")
    assert code == 0 and "(deg)" in stdout
    np.testing.assert_allclose(np.radians(read_commands(tmp_path / "deg_out.csv")[:, 1:]), read_commands(tmp_path / "rad.csv")[:, 1:], rtol=0, atol=1e-12)


def rsi_robot_file(path, *, home=None):
    """A ``kind = "rsi"`` robot file (never connected here) with the r3's limits, without [kinematics]."""
    limits = pl.sim.ManutecR3(dt=DT).limits
    lines = ['[robot]\nname = "kr"\njoints = 6\ndt = 0.004\nunits = "rad"']
    if home is not None:
        lines.append(f"home = {list(home)}")
    lines += ["[limits]", *(f"{key} = {getattr(limits, key).tolist()}" for key in ("position_min", "position_max", "speed", "acceleration"))]
    lines += ['[connection]\nkind = "rsi"\nport = 1\n']
    path.write_text("\n".join(lines))
    return path


def test_a_robot_with_a_home_and_no_kinematics_takes_joint_paths(cli, refused, tmp_path):
    robot_file = rsi_robot_file(tmp_path / "kr.toml", home=pl.sim.ManutecR3().home.tolist())
    path, q = write_path(tmp_path / "path.csv", 0.004)
    code, _, err = cli("apply", path, "--robot", robot_file, "-o", tmp_path / "plain.csv")
    assert code == 0, err
    np.testing.assert_array_equal(read_commands(tmp_path / "plain.csv")[:, 1:], q)
    cartesian = pl.io.write_path(tmp_path / "tcp.csv", pl.paths.circle(center=(0.8, 0.0, 0.8), radius=0.05, speed=0.1, dt=0.004))
    err = refused("apply", cartesian, "--robot", robot_file, "-o", tmp_path / "c.csv")
    assert err == f"pathlearn: error: {cartesian}: a Cartesian path needs the robot's kinematics ([kinematics] in {robot_file})\n"


def test_a_path_at_another_period_is_resampled_and_says_so(cli, robot_file, inputs, tmp_path):
    _, _, ff_file, _ = inputs
    path, _ = write_path(tmp_path / "fine.csv", 0.004)
    code, stdout, _ = cli("apply", path, "--ff", ff_file, "--robot", robot_file, "-o", tmp_path / "c.csv")
    assert code == 0 and "rows every 4 ms, resampled to 251 samples every 8 ms" in stdout
    assert read_commands(tmp_path / "c.csv").shape == (251, 7)


def test_nothing_is_overwritten_without_force(cli, refused, robot_file, inputs, tmp_path):
    path, _, ff_file, _ = inputs
    out = tmp_path / "commands.csv"
    out.write_text("mine\n")
    assert "-o: " in refused("apply", path, "--ff", ff_file, "--robot", robot_file, "-o", out)
    assert out.read_text() == "mine\n"
    assert cli("apply", path, "--ff", ff_file, "--robot", robot_file, "-o", out, "--force")[0] == 0
    assert out.read_text().startswith("time,command_1,")


def test_bad_inputs_are_one_line_errors(refused, robot_file, inputs, tmp_path):
    path, _, ff_file, _ = inputs
    out = tmp_path / "c.csv"
    assert "--ff: no such file" in refused("apply", path, "--ff", tmp_path / "none.npz", "--robot", robot_file, "-o", out)
    assert "path: no such file" in refused("apply", tmp_path / "none.csv", "--ff", ff_file, "--robot", robot_file, "-o", out)
    assert "--robot: no such file" in refused("apply", path, "--ff", ff_file, "--robot", tmp_path / "none.toml", "-o", out)
    other, _ = write_ff(tmp_path / "other.npz", [2.0, -1.0], command_dt=0.004)
    assert f"fitted to commands every 4 ms, the robot's period is 8 ms ({robot_file})" in refused(
        "apply", path, "--ff", other, "--robot", robot_file, "-o", out
    )
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    assert "junk.npz" in refused("apply", path, "--ff", tmp_path / "junk.npz", "--robot", robot_file, "-o", out)
    far, _ = write_path(tmp_path / "far.csv", DT, amplitude=3.0)  # beyond the position limits
    assert "far.csv: the path: joint 5 (column q_5) at time " in refused("apply", far, "--ff", ff_file, "--robot", robot_file, "-o", out)
    assert not out.exists()


def test_help_ends_with_an_example(help_text):
    lines = help_text("apply").rstrip().splitlines()
    assert lines[-2] == "example:" and lines[-1].startswith("  pathlearn apply newpath.csv")


def test_a_path_with_joint_and_cartesian_columns_is_a_joint_path(cli, robot_file, inputs, tmp_path):
    path, q, _, _ = inputs
    lines = path.read_text().splitlines()
    both = tmp_path / "both.csv"
    both.write_text("\n".join([lines[0] + ",x,y,z", *(line + ",1.0,0.0,1.0" for line in lines[1:])]) + "\n")  # x, y, z far out of reach
    code, stdout, err = cli("apply", both, "--robot", robot_file, "-o", tmp_path / "plain.csv")
    assert code == 0, err
    assert "joint path, 251 rows" in stdout
    np.testing.assert_array_equal(read_commands(tmp_path / "plain.csv")[:, 1:], q)
