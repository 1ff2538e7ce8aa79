"""``pathlearn excitation``: the training motion of pl.training_motion written as commands."""

from __future__ import annotations

import numpy as np

import pathlearn as pl
from pathlearn.robots.adapter import ControllerError

from .conftest import read_commands


def test_writes_the_training_motion_of_the_robot_file(cli, robot_file, tmp_path):
    out = tmp_path / "motion.csv"
    code, stdout, _ = cli("excitation", "--robot", robot_file, "-o", out, "--period", "0.016", "--samples", "150", "--seed", "3")
    assert code == 0 and f"wrote {out}" in stdout
    robot = pl.load_robot(robot_file)
    expected = pl.training_motion(robot, n_samples=150, period=0.016, seed=3)
    table = read_commands(out)
    np.testing.assert_array_equal(table[:, 1:], expected)  # shortest round-trip floats: bit for bit
    np.testing.assert_array_equal(table[:, 0], np.arange(expected.shape[0]) * robot.dt)
    robot.limits.check(table[:, 1:], robot.dt)


def test_degrees_and_parquet(cli, robot_file, tmp_path):
    assert cli("excitation", "--robot", robot_file, "-o", tmp_path / "rad.csv")[0] == 0
    assert cli("excitation", "--robot", robot_file, "-o", tmp_path / "deg.csv", "--degrees")[0] == 0
    np.testing.assert_allclose(np.radians(read_commands(tmp_path / "deg.csv")[:, 1:]), read_commands(tmp_path / "rad.csv")[:, 1:], rtol=0, atol=1e-12)


def test_nothing_is_overwritten_without_force(cli, refused, robot_file, tmp_path):
    out = tmp_path / "motion.csv"
    out.write_text("mine\n")
    assert "exists; use --force to overwrite it" in refused("excitation", "--robot", robot_file, "-o", out)
    assert out.read_text() == "mine\n"
    assert cli("excitation", "--robot", robot_file, "-o", out, "--force")[0] == 0
    assert out.read_text().startswith("time,command_1,")


def test_bad_inputs_are_one_line_errors(refused, robot_file, tmp_path):
    assert "--robot: no such file" in refused("excitation", "--robot", tmp_path / "none.toml", "-o", tmp_path / "m.csv")
    assert "-o: expected a file ending in .csv" in refused("excitation", "--robot", robot_file, "-o", tmp_path / "m.txt")
    assert "-o: the folder" in refused("excitation", "--robot", robot_file, "-o", tmp_path / "no" / "m.csv")
    assert "--period: expected a positive integer multiple of the robot period 0.008 s, got 0.012 s" in refused(
        "excitation", "--robot", robot_file, "-o", tmp_path / "m.csv", "--period", "0.012"
    )
    assert "--samples: expected an integer >= 8, got 3" in refused("excitation", "--robot", robot_file, "-o", tmp_path / "m.csv", "--samples", "3")
    assert "--seed: expected a seed, an integer >= 0, got -1" in refused("excitation", "--robot", robot_file, "-o", tmp_path / "m.csv", "--seed", "-1")
    bad = tmp_path / "bad.toml"
    bad.write_text('[robot]\njoints = 6\ndt = -1\n[connection]\nkind = "sim"\n')
    assert "bad.toml" in refused("excitation", "--robot", bad, "-o", tmp_path / "m.csv")
    assert not (tmp_path / "m.csv").exists()


def test_a_joint_that_cannot_be_excited_is_named_from_1(refused, tmp_path):
    limits = pl.sim.ManutecR3().limits
    speed = limits.speed.copy()
    speed[2] = 1e-3  # joint 3 can hardly move
    lines = ['[robot]\nname = "kr"\njoints = 6\ndt = 0.004\nunits = "rad"\nresolution = 1e-4\n[limits]']
    lines += [f"{key} = {value.tolist()}" for key, value in (("position_min", limits.position_min), ("position_max", limits.position_max), ("speed", speed))]
    lines += [f"acceleration = {limits.acceleration.tolist()}", '[connection]\nkind = "rsi"\n']
    robot_file = tmp_path / "kr.toml"
    robot_file.write_text("\n".join(lines))
    err = refused("excitation", "--robot", robot_file, "-o", tmp_path / "m.csv")
    assert err.startswith(f"pathlearn: error: --robot: {robot_file}: [limits]: joint 3 cannot be excited by more than "), err


def test_a_failure_of_the_robot_exits_1(cli, robot_file, tmp_path, monkeypatch):
    def fails(*args, **kwargs):
        raise ControllerError("the controller fell silent")

    monkeypatch.setattr(pl.identification, "training_motion", fails)
    code, _, err = cli("excitation", "--robot", robot_file, "-o", tmp_path / "m.csv")
    assert code == 1 and err == "pathlearn: error: the robot failed: the controller fell silent\n"


def test_help_ends_with_an_example(help_text):
    lines = help_text("excitation").rstrip().splitlines()
    assert lines[-2] == "example:" and lines[-1].startswith("  pathlearn excitation --robot")
