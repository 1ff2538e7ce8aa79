"""``pathlearn learn``: learning on the robot of the file gives the commands of pl.learn_path."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.cli._common import note
from pathlearn.robots.adapter import ControllerError

from .conftest import in_degrees, read_commands
from .test_apply import DT, write_path


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    robot = pl.sim.ManutecR3(dt=DT)
    run = robot.execute(pl.training_motion(robot, period=0.016))
    return pl.identify(run.command, run.measured, period=0.016).save(tmp_path_factory.mktemp("learn") / "model.npz")


def test_the_commands_are_those_of_learn_path(cli, model_file, robot_file, tmp_path):
    path, q = write_path(tmp_path / "path.csv", DT)
    out, commands, log = tmp_path / "learned.npz", tmp_path / "learned.csv", tmp_path / "best.csv"
    argv = ("learn", path, "--robot", robot_file, "--model", model_file, "-o", out, "--commands", commands, "--log", log, "--iterations", "3", "--no-progress")
    code, stdout, _ = cli(*argv)
    assert code == 0 and "best run" in stdout and f"wrote {out}" in stdout
    expected = pl.learn_path(pl.load_robot(robot_file), pl.TimeSeries(q, DT), pl.JointModels.load(model_file), iterations=3, progress=False)
    saved = pl.LearnResult.load(out)
    assert saved.best_iteration == expected.best_iteration and len(saved.runs) == len(expected.runs) and saved.stop_reason == expected.stop_reason
    for a, b in zip(saved.runs, expected.runs):
        np.testing.assert_array_equal(a.measured, b.measured)
    np.testing.assert_array_equal(saved.commands, expected.commands)
    np.testing.assert_array_equal(read_commands(commands)[:, 1:], expected.commands)
    best = pl.io.read_log(log)
    np.testing.assert_array_equal(best.measured, expected.best_run.measured)
    assert expected.best_run.measured.std(axis=0).max() > 0  # the robot moved
    # learning reduced the error on the path
    assert expected.history[expected.best_iteration].criterion < expected.history[0].criterion


def test_degrees_in_degrees_out(cli, model_file, robot_file, tmp_path):
    path, _ = write_path(tmp_path / "path.csv", DT)
    degrees = in_degrees(path, tmp_path / "deg.csv")
    common = ("--robot", robot_file, "--model", model_file, "--iterations", "1", "--no-progress")
    assert cli("learn", path, *common, "-o", tmp_path / "rad.npz", "--commands", tmp_path / "rad_c.csv", "--log", tmp_path / "rad_l.csv")[0] == 0
    code, _, err = cli(
        "learn", degrees, *common, "-o", tmp_path / "deg.npz", "--commands", tmp_path / "deg_c.csv", "--log", tmp_path / "deg_l.csv", "--degrees"
    )
    assert code == 0, err
    np.testing.assert_allclose(np.radians(read_commands(tmp_path / "deg_c.csv")[:, 1:]), read_commands(tmp_path / "rad_c.csv")[:, 1:], rtol=0, atol=1e-12)
    a, b = pl.io.read_log(tmp_path / "rad_l.csv"), pl.io.read_log(tmp_path / "deg_l.csv", degrees=True)
    np.testing.assert_allclose(b.measured, a.measured, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        pl.LearnResult.load(tmp_path / "deg.npz").commands, pl.LearnResult.load(tmp_path / "rad.npz").commands, rtol=0, atol=1e-12
    )  # rad


def test_the_limit_notes_count_joints_from_1(cli, model_file, robot_file, tmp_path):
    path, _ = write_path(tmp_path / "path.csv", DT)
    code, stdout, _ = cli(
        "learn", path, "--robot", robot_file, "--model", model_file, "-o", tmp_path / "l.npz", "--iterations", "2", "--max-deviation", "1e-5", "--no-progress"
    )
    assert code == 0
    notes = [line.split("limits: ", 1)[1] for line in stdout.splitlines() if "limits: " in line]
    assert notes and all(n.startswith("clamped ") and n.endswith(" to --max-deviation") for n in notes if "max" in n), notes
    saved = pl.LearnResult.load(tmp_path / "l.npz")
    library = [n for it in saved.history for n in it.limited]
    assert notes == [note(n, dt=DT) for n in library] and any("joints [0, " in n for n in library) and not any("joints [" in n for n in notes)


def test_a_failure_of_the_robot_exits_1_and_writes_nothing(cli, model_file, robot_file, tmp_path, monkeypatch):
    def execute(self, commands):
        raise ControllerError("the controller stopped the motion: a set point beyond the limits")

    monkeypatch.setattr(pl.sim.ManutecR3, "execute", execute)
    path, _ = write_path(tmp_path / "path.csv", DT)
    code, _, err = cli("learn", path, "--robot", robot_file, "--model", model_file, "-o", tmp_path / "l.npz", "--no-progress")
    assert code == 1 and err == "pathlearn: error: the robot failed: the controller stopped the motion: a set point beyond the limits\n"
    assert not (tmp_path / "l.npz").exists()  # it failed on the first run: nothing to keep


def test_a_failure_after_some_runs_keeps_them_beside_the_output(cli, model_file, robot_file, tmp_path, monkeypatch):
    original, calls = pl.sim.ManutecR3.execute, []

    def execute(self, commands):
        calls.append(1)
        if len(calls) % 3 == 0:
            raise ControllerError("the controller fell silent")
        return original(self, commands)

    monkeypatch.setattr(pl.sim.ManutecR3, "execute", execute)
    path, q = write_path(tmp_path / "path.csv", DT)
    out = tmp_path / "l.npz"
    for partial in ("l.partial.npz", "l.partial-2.npz"):  # like execute's partial logs: never replaced, not even with --force
        code, _, err = cli("learn", path, "--robot", robot_file, "--model", model_file, "-o", out, "--iterations", "5", "--no-progress", "--force")
        assert code == 1
        assert err.splitlines() == [
            f"pathlearn: the 2 runs done before the failure are in {tmp_path / partial}",
            "pathlearn: error: the robot failed: the controller fell silent",
        ]
        kept = pl.LearnResult.load(tmp_path / partial)
        assert len(kept.runs) == 2 and kept.stop_reason == "stopped: ControllerError: the controller fell silent"
        np.testing.assert_array_equal(kept.runs[0].command, q)
    assert not out.exists()  # nothing to -o
    monkeypatch.setattr(pl.sim.ManutecR3, "execute", original)
    code, _, err = cli("fit", path, tmp_path / "l.partial.npz", "--model", model_file, "-o", tmp_path / "ff.npz")
    assert code == 0
    assert err == (
        f"pathlearn: warning: {tmp_path / 'l.partial.npz'}: learning was stopped: ControllerError: the controller fell silent; fitting to its best run so far\n"
    )


def test_bad_inputs_are_one_line_errors(refused, model_file, robot_file, tmp_path):
    path, _ = write_path(tmp_path / "path.csv", DT)
    out = tmp_path / "l.npz"
    common = ("--robot", robot_file, "--model", model_file, "--no-progress")
    assert "path: no such file" in refused("learn", tmp_path / "none.csv", *common, "-o", out)
    assert "--iterations: expected a number >= 1" in refused("learn", path, *common, "-o", out, "--iterations", "0")
    same = tmp_path / "same.csv"
    assert "--log: the same file as --commands" in refused("learn", path, *common, "-o", out, "--commands", same, "--log", same)
    assert "--commands: the folder" in refused("learn", path, *common, "-o", out, "--commands", tmp_path / "no" / "c.csv")
    fast = tmp_path / "fast.toml"
    fast.write_text('[robot]\njoints = 6\ndt = 0.004\n[connection]\nkind = "sim"\n')
    assert "the robot's period is 4 ms" in refused("learn", path, "--robot", fast, "--model", model_file, "-o", out)
    for bad in ("nan", "-1", "0"):
        assert (
            refused("learn", path, *common, "-o", out, "--max-deviation", bad)
            == f"pathlearn: error: --max-deviation: expected a finite number > 0, got {float(bad)!r}\n"
        )
    out.write_text("mine\n")
    assert "exists; use --force" in refused("learn", path, *common, "-o", out)
    assert out.read_text() == "mine\n"


def test_help_ends_with_an_example(help_text):
    text = help_text("learn")
    assert "5 runs without a 1 % drop" in " ".join(text.split()) and "up to 10 s" in text
    lines = text.rstrip().splitlines()
    assert lines[-2] == "example:" and lines[-1].startswith("  pathlearn learn path.csv --robot")


def test_what_the_learner_did_is_printed_with_joints_from_1(cli, model_file, robot_file, tmp_path, monkeypatch):
    real = pl.learn_path

    def learn_path(*args, **kwargs):
        result = real(*args, **kwargs)
        it = result.history[1]
        said = dataclasses.replace(it, actions=("joint 2 stalled at 0.2 mrad rms, 12x its noise level: model refined from runs 0-1",))
        return dataclasses.replace(result, history=(result.history[0], said, *result.history[2:]))

    monkeypatch.setattr(pl, "learn_path", learn_path)
    path, _ = write_path(tmp_path / "path.csv", DT)
    code, out, err = cli("learn", path, "--robot", robot_file, "--model", model_file, "-o", tmp_path / "l.npz", "--iterations", "2", "--no-progress")
    assert code == 0, err
    assert "           learning: joint 3 stalled at 0.2 mrad rms, 12x its noise level: model refined from runs 0-1\n" in out


def test_learning_from_a_trackers_logs_one_per_run(cli, refused, model_file, robot_file, tmp_path, monkeypatch):
    """The tracker's software writes each run's log (mm, its own clock) as the robot finishes it;
    ``learn --sensor-log`` waits for each and learns the error the tracker saw."""
    folder = tmp_path / "tracker"
    folder.mkdir()
    tracker = pl.sim.LaserTracker(pl.sim.ManutecR3().kinematics, seed=3, clock_offset=12.5)
    executed = pl.sim.ManutecR3.execute
    runs: list = []

    def execute(self, commands):
        run = executed(self, commands)
        pl.io.write_tcp_log(folder / f"run{len(runs)}.csv", tracker.measure(run), unit="mm")
        runs.append(run)
        return run

    monkeypatch.setattr(pl.sim.ManutecR3, "execute", execute)
    path, q = write_path(tmp_path / "path.csv", DT)
    out = tmp_path / "learned.npz"
    argv = ("learn", path, "--robot", robot_file, "--model", model_file, "-o", out, "--iterations", "4", "--no-progress")
    code, stdout, err = cli(*argv, "--sensor-log", folder / "run{run}.csv", "--sensor-unit", "mm")
    assert code == 0, err
    assert "sensed pose error" in stdout and "(encoders" in stdout
    learned = pl.LearnResult.load(out)
    assert learned.sensed and len(learned.measurements) == len(learned.runs) == len(runs)
    kin = pl.sim.ManutecR3().kinematics
    true = [pl.metrics.path_errors(kin, q, run.true).pose_mean for run in learned.runs]
    assert true[learned.best_iteration] < 0.1 * true[0]
    # the log of the next run never comes: the runs so far are kept beside -o
    monkeypatch.setattr(pl.sim.ManutecR3, "execute", executed)
    common = ("learn", path, "--robot", robot_file, "--model", model_file, "--no-progress")
    err = refused(*common, "-o", tmp_path / "again.npz", "--iterations", "2", "--sensor-log", tmp_path / "none{run}.csv", "--sensor-wait", "0")
    assert "sensor log: no file" in err and "none0.csv" in err
    assert not (tmp_path / "again.npz").exists()
    assert refused(*common, "-o", tmp_path / "third.npz", "--sensor-log", folder / "run.csv").startswith(
        "pathlearn: error: --sensor-log: expected a file name with {run}"
    )
    # the logs are in mm: read as m (no --sensor-unit), the first run's alignment refuses them
    err = refused(*common, "-o", tmp_path / "fourth.npz", "--iterations", "2", "--sensor-log", folder / "run{run}.csv")
    assert err.startswith("pathlearn: error: --sensor-log: the sensed TCP moves over "), err
    assert "another unit (mm read as m?)" in err
