"""The verbs chained on a ``kind = "sim"`` robot file: excitation, execute, identify, learn, fit,
apply, execute, evaluate; the filter's commands beat the plain path."""

from __future__ import annotations

import json

import numpy as np

import pathlearn as pl

from .conftest import read_commands
from .test_apply import DT, write_path


def test_from_a_robot_file_to_corrected_commands(cli, robot_file, tmp_path):
    def ok(*argv):
        code, out, err = cli(*argv)
        assert code == 0, err
        return out

    ok("excitation", "--robot", robot_file, "-o", tmp_path / "motion.csv", "--period", "0.016")
    ok("execute", tmp_path / "motion.csv", "--robot", robot_file, "-o", tmp_path / "log.csv", "--no-progress")
    ok("identify", tmp_path / "log.csv", "-o", tmp_path / "model.npz", "--period", "0.016")
    path, _ = write_path(tmp_path / "path.csv", DT)
    ok("learn", path, "--robot", robot_file, "--model", tmp_path / "model.npz", "-o", tmp_path / "learned.npz", "--iterations", "4", "--no-progress")
    ok("fit", path, tmp_path / "learned.npz", "--model", tmp_path / "model.npz", "--robot", robot_file, "-o", tmp_path / "ff.npz")
    new, q_new = write_path(tmp_path / "new.csv", DT, amplitude=0.25)
    ok("apply", new, "--ff", tmp_path / "ff.npz", "--robot", robot_file, "-o", tmp_path / "commands.csv")
    pl.io.write_commands(tmp_path / "uncorrected.csv", q_new, DT)  # the path itself as commands
    ok("execute", tmp_path / "uncorrected.csv", "--robot", robot_file, "-o", tmp_path / "plain.csv", "--no-progress")
    ok("execute", tmp_path / "commands.csv", "--robot", robot_file, "-o", tmp_path / "corrected.csv", "--no-progress")
    np.testing.assert_array_equal(pl.io.read_log(tmp_path / "corrected.csv").command, read_commands(tmp_path / "commands.csv")[:, 1:])
    ok("evaluate", tmp_path / "plain.csv", "--path", new, "--robot", robot_file, "--out", tmp_path / "plain")
    ok("evaluate", tmp_path / "corrected.csv", "--path", new, "--robot", robot_file, "--out", tmp_path / "corrected")
    before = json.loads((tmp_path / "plain" / "errors.json").read_text())["mean"]
    after = json.loads((tmp_path / "corrected" / "errors.json").read_text())["mean"]
    assert after["pose_mm"] < 0.5 * before["pose_mm"], (before, after)
