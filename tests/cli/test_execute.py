"""``pathlearn execute``: a command file run on the robot of the file, its log written."""

from __future__ import annotations

import socket

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.cli import main
from pathlearn.robots.adapter import ControllerError
from pathlearn.robots.testing import RsiController

DT = 0.008


def motion(n=100, dt=DT, *, amplitude=0.05):
    """Commands from the r3's home, rest to rest over ``n`` samples: (n, 6) rad."""
    t = np.arange(n) / (n - 1)
    return pl.sim.ManutecR3().home + amplitude * np.outer(1 - np.cos(2 * np.pi * t), [1, -1, 1, 1, -1, 1])


@pytest.fixture
def commands(tmp_path):
    u = motion()
    return pl.io.write_commands(tmp_path / "motion.csv", u, DT), u


def test_the_log_holds_what_the_robot_of_the_file_measured(cli, robot_file, commands, tmp_path):
    file, u = commands
    out = tmp_path / "log.csv"
    code, stdout, err = cli("execute", file, "--robot", robot_file, "-o", out)
    assert code == 0, err
    assert f"{file}: 100 rows of 6 joints every 8 ms (0.792 s) to run on r3 (kind = 'sim'" in stdout
    assert err.startswith("executing 100 rows on r3 ... done in ") and len(err.splitlines()) == 1
    log = pl.io.read_log(out)
    expected = pl.load_robot(robot_file).execute(u)  # a fresh robot of the file: the same noise
    np.testing.assert_array_equal(log.command, u)
    np.testing.assert_array_equal(log.measured, expected.measured)
    np.testing.assert_array_equal(log.true, expected.true)
    assert log.dt == DT and np.abs(log.measured - u).max() > 1e-3  # the robot lags its commands
    assert "how the robot tracked its commands (the path's errors are pathlearn evaluate's, against the path):" in stdout
    error = 1e3 * np.abs(u - expected.measured)
    rows = [line.split() for line in stdout.splitlines() if line.startswith("  ") and line.split()[0].isdigit()]
    assert [int(r[0]) for r in rows] == [1, 2, 3, 4, 5, 6]
    np.testing.assert_allclose([float(r[1]) for r in rows], error.mean(axis=0), atol=5e-5)
    np.testing.assert_allclose([float(r[2]) for r in rows], error.max(axis=0), atol=5e-5)
    assert "controller:" not in stdout  # the sim has no cycle loop to report


def test_degrees_parquet_and_no_progress(cli, robot_file, commands, tmp_path):
    file, u = commands
    degrees = pl.io.write_commands(tmp_path / "motion_deg.parquet", u, DT, degrees=True)
    assert cli("execute", file, "--robot", robot_file, "-o", tmp_path / "a.csv")[0] == 0
    code, _, err = cli("execute", degrees, "--robot", robot_file, "-o", tmp_path / "b.parquet", "--degrees", "--no-progress")
    assert code == 0 and err == ""
    a, b = pl.io.read_log(tmp_path / "a.csv"), pl.io.read_log(tmp_path / "b.parquet", degrees=True)  # degrees in, degrees out
    np.testing.assert_allclose(b.command, a.command, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.measured, a.measured, rtol=0, atol=1e-9)
    np.testing.assert_allclose(pl.io.read_log(tmp_path / "b.parquet").command, np.degrees(u), rtol=1e-12)


def test_nothing_is_overwritten_without_force(cli, refused, robot_file, commands, tmp_path):
    file, _ = commands
    out = tmp_path / "log.csv"
    out.write_text("mine\n")
    assert "-o: " in refused("execute", file, "--robot", robot_file, "-o", out)
    assert out.read_text() == "mine\n"
    assert cli("execute", file, "--robot", robot_file, "-o", out, "--force")[0] == 0
    assert out.read_text().startswith("time,command_1,")


@pytest.fixture
def never_executed(monkeypatch):
    def execute(self, commands):
        raise AssertionError("execute was called")

    monkeypatch.setattr(pl.sim.ManutecR3, "execute", execute)


def test_commands_beyond_the_limits_are_refused_before_anything_moves(refused, robot_file, tmp_path, never_executed):
    u = motion()
    u[30:, 2] += 0.05  # a jump on joint 3 into row 30
    file = pl.io.write_commands(tmp_path / "jump.csv", u, DT)
    err = refused("execute", file, "--robot", robot_file, "-o", tmp_path / "log.csv")
    assert f"{file}: commands: the speed from time 0.232 s to 0.24 s on joint 3 (column command_3) is " in err  # joints from 1, as the columns
    assert err.rstrip().endswith("rad/s; nothing was sent")
    assert "degrees" not in err
    deg = pl.io.write_commands(tmp_path / "deg.csv", motion(), DT, degrees=True)  # read as radians: far beyond the position limits
    err = refused("execute", deg, "--robot", robot_file, "-o", tmp_path / "log.csv")
    assert f"{deg}: commands: joint 2 (column command_2) at time 0 s is 20 rad, above position_max" in err
    assert "in degrees the file's angles would be within the position limits: if it is in degrees, use --degrees; nothing was sent" in err
    assert not (tmp_path / "log.csv").exists()


def test_commands_at_another_period_are_refused_not_resampled(refused, robot_file, tmp_path, never_executed):
    fine = pl.io.write_commands(tmp_path / "fine.csv", motion(200), 0.004)
    err = refused("execute", fine, "--robot", robot_file, "-o", tmp_path / "log.csv")
    assert f"{fine}: commands every 4 ms, the robot's period is 8 ms ({robot_file})" in err and "not resampled" in err


def test_bad_files_are_one_line_errors(refused, robot_file, commands, tmp_path, never_executed):
    file, u = commands
    out = tmp_path / "log.csv"
    assert "commands: no such file" in refused("execute", tmp_path / "none.csv", "--robot", robot_file, "-o", out)
    assert "--robot: no such file" in refused("execute", file, "--robot", tmp_path / "none.toml", "-o", out)
    path = tmp_path / "path.csv"  # a joint path, not commands
    path.write_text("time,q_1\n0.0,0.1\n0.008,0.1\n")
    err = refused("execute", path, "--robot", robot_file, "-o", out)
    assert (
        err
        == f"pathlearn: error: {path}: no column 'command_1'; the file's columns are 'time', 'q_1'; a command file has time, command_1 .. command_n (as excitation, apply and learn --commands write them)\n"
    )
    five = pl.io.write_commands(tmp_path / "five.csv", u[:, :5], DT)
    assert f"{five}: 5 command columns (command_1 ..), the robot of {robot_file} has 6 joints" in refused("execute", five, "--robot", robot_file, "-o", out)
    assert "-o: the folder" in refused("execute", file, "--robot", robot_file, "-o", tmp_path / "no" / "log.csv")
    assert not out.exists()


def test_a_failure_of_the_robot_exits_1_and_keeps_the_rows_recorded(cli, robot_file, commands, tmp_path, monkeypatch):
    file, u = commands
    recorded = pl.Run(dt=DT, command=u[:40], measured=u[:40] - 1e-3)

    def execute(self, commands):
        raise ControllerError("the controller stopped the motion: 100 late replies", run=recorded)

    monkeypatch.setattr(pl.sim.ManutecR3, "execute", execute)
    out = tmp_path / "log.csv"
    for partial in ("log.partial.csv", "log.partial-2.csv"):  # a partial log is never replaced
        code, _, err = cli("execute", file, "--robot", robot_file, "-o", out)
        assert code == 1
        assert err.splitlines() == [
            "executing 100 rows on r3 ... failed",
            f"pathlearn: the 40 rows recorded before the failure are in {tmp_path / partial}",
            "pathlearn: error: the robot failed: the controller stopped the motion: 100 late replies",
        ]
        log = pl.io.read_log(tmp_path / partial)
        np.testing.assert_array_equal(log.measured, recorded.measured)
    assert not out.exists()
    monkeypatch.setattr(pl.sim.ManutecR3, "execute", lambda self, c: (_ for _ in ()).throw(ControllerError("no packet")))
    code, _, err = cli("execute", file, "--robot", robot_file, "-o", out, "--no-progress")
    assert code == 1 and err == "pathlearn: error: the robot failed: no packet\n"
    assert sorted(p.name for p in tmp_path.glob("log*")) == ["log.partial-2.csv", "log.partial.csv"]


def test_help_ends_with_an_example(help_text):
    text = help_text("execute")
    assert "log.partial.csv" in text and "--no-progress" in text and "waits up to 10 s" in text
    lines = text.rstrip().splitlines()
    assert lines[-2] == "example:" and lines[-1] == "  pathlearn execute motion.csv --robot robot.toml -o log.csv"


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rsi_robot_file(path, port):
    """A ``kind = "rsi"`` robot file on loopback with the simulated r3's limits, 4 ms."""
    limits = pl.sim.ManutecR3(dt=0.004).limits
    lines = ['[robot]\nname = "kr"\njoints = 6\ndt = 0.004\nunits = "rad"\n[limits]']
    lines += [f"{key} = {getattr(limits, key).tolist()}" for key in ("position_min", "position_max", "speed", "acceleration")]
    lines += [f'[connection]\nkind = "rsi"\nport = {port}\nhost = "127.0.0.1"\n']
    path.write_text("\n".join(lines))
    return path


def test_a_port_in_use_is_a_bad_robot_file(refused, tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        robot_file = rsi_robot_file(tmp_path / "kr.toml", port)
        file = pl.io.write_commands(tmp_path / "motion.csv", motion(126, 0.004), 0.004)
        err = refused("execute", file, "--robot", robot_file, "-o", tmp_path / "log.csv", "--no-progress")
    assert f"--robot: {robot_file} ([connection].host, port): cannot bind UDP 127.0.0.1:{port}" in err
    assert not (tmp_path / "log.csv").exists()


def test_execute_through_kuka_rsi_on_the_simulated_controller(cli, tmp_path):
    """Half a second through the RSI adapter against the simulated controller, lockstep."""
    sim = pl.sim.ManutecR3(dt=0.004)
    port = free_port()
    robot_file = rsi_robot_file(tmp_path / "kr.toml", port)
    u = motion(126, 0.004)  # 0.5 s, from the home the controller starts at
    file = pl.io.write_commands(tmp_path / "motion.csv", u, 0.004)
    out = tmp_path / "log.csv"
    with RsiController(sim, port=port) as ctrl:
        code, stdout, err = cli("execute", file, "--robot", robot_file, "-o", out, "--no-progress")
        status = ctrl.status()
    assert code == 0, err
    assert f"to run on kr (KUKA RSI on UDP 127.0.0.1:{port})" in stdout
    log = pl.io.read_log(out)
    assert log.late is not None and log.missed is not None and log.sequence is not None
    late, missed = int(np.count_nonzero(log.late)), int(log.missed.sum())
    assert f"controller: {late} late replies, {missed} missed cycles, 0 safety-layer actions, 25 cycles of approach and hold" in stdout
    assert status.running and status.cycles >= 126 + 25
    np.testing.assert_allclose(log.command, u, rtol=0, atol=0)
    direct = pl.sim.ManutecR3(dt=0.004).execute(u)
    np.testing.assert_allclose(log.measured, direct.measured, rtol=0, atol=1.01 * sim.resolution.max())  # to single encoder counts


def test_through_a_controller_progress_counts_the_cycles_answered(cli, tmp_path):
    sim = pl.sim.ManutecR3(dt=0.004)
    port = free_port()
    robot_file = rsi_robot_file(tmp_path / "kr.toml", port)
    file = pl.io.write_commands(tmp_path / "motion.csv", motion(300, 0.004), 0.004)
    with RsiController(sim, port=port):
        code, _, err = cli("execute", file, "--robot", robot_file, "-o", tmp_path / "log.csv")
    assert code == 0, err
    lines = err.splitlines()
    assert lines[0] == f"waiting up to 10 s for the controller's first packet on UDP 127.0.0.1:{port}"  # said before the wait
    assert lines[1] == "executing 300 rows on kr ..." and lines[-1].startswith("done in ")
    assert "controller cycles answered" in err


def test_the_verb_is_listed_between_excitation_and_identify(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    listed = capsys.readouterr().out.split("{", 1)[1].split("}", 1)[0].split(",")
    assert listed[listed.index("excitation") + 1 : listed.index("identify")] == ["execute"]
