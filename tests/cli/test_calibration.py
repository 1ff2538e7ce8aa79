"""``pathlearn calibration`` and ``fit --calibration-log``: the static calibration from the command
line, on the simulated r3 of a robot file: the motion written, executed, seen by a tracker, and the
filter's static term the one ``Feedforward.fit(..., deflection=static_deflection(...))`` gives."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.sensing import calibration_motion, calibration_poses, static_deflection

from .conftest import read_commands
from .test_apply import DT, rsi_robot_file, write_path

Q = [f"q_{i}" for i in range(1, 7)]


def write_poses(path, poses, *, degrees=False) -> Path:
    values = np.degrees(poses) if degrees else poses
    path.write_text("\n".join([",".join(Q), *(",".join(repr(float(v)) for v in row) for row in values)]) + "\n")
    return path


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """On the sim of a robot file: a model at 16 ms, a path learned from a tracker, the calibration
    motion written by the command line, run by ``pathlearn execute`` and logged by the tracker in mm."""
    from pathlearn.cli import main

    folder = tmp_path_factory.mktemp("calibration")
    robot_file = folder / "robot.toml"
    robot_file.write_text('[robot]\nname = "r3"\njoints = 6\ndt = 0.008\n[connection]\nkind = "sim"\n')
    robot = pl.load_robot(robot_file)
    run = robot.execute(pl.training_motion(robot, period=0.016))
    model = pl.identify(run.command, run.measured, period=0.016)
    path_file, q = write_path(folder / "path.csv", DT, amplitude=0.2)
    tracker = pl.sim.LaserTracker(robot.kinematics, seed=4, clock_offset=7.0)
    learned = pl.learn_path(robot, pl.TimeSeries(q, DT), model, iterations=1, progress=False, sensor=tracker)
    motion, log, tcp = folder / "motion.csv", folder / "log.csv", folder / "tracker.csv"
    assert main(["calibration", "--robot", str(robot_file), "-o", str(motion), "--random", "6", "--seed", "2"]) == 0
    assert main(["execute", str(motion), "--robot", str(robot_file), "-o", str(log), "--no-progress"]) == 0
    calibration_run = pl.io.read_log(log)
    assert calibration_run.true is not None  # the sim logs its link-side angles: what the tracker sees
    pl.io.write_tcp_log(tcp, pl.sim.LaserTracker(robot.kinematics, seed=9, clock_offset=40.0).measure(calibration_run), unit="mm")
    return {
        "robot_file": robot_file,
        "robot": robot,
        "model": model,
        "model_file": model.save(folder / "model.npz"),
        "path": path_file,
        "q": q,
        "learned": learned,
        "learned_file": learned.save(folder / "learned.npz"),
        "motion": motion,
        "log": log,
        "tcp": tcp,
    }


def fit_argv(c, out, *extra):
    return ("fit", c["path"], c["learned_file"], "--model", c["model_file"], "--robot", c["robot_file"], "-o", out, *extra)


def test_the_motion_is_calibration_motion_at_the_random_poses_of_the_robot_file(calibrated):
    robot = calibrated["robot"]
    expected = calibration_motion(robot, calibration_poses(robot, 6, seed=2))
    table = read_commands(calibrated["motion"])
    np.testing.assert_array_equal(table[:, 1:], expected)  # shortest round-trip floats: bit for bit
    np.testing.assert_array_equal(table[:, 0], np.arange(expected.shape[0]) * robot.dt)


def test_fit_with_the_calibration_gives_the_static_term_of_feedforward_fit(cli, calibrated, tmp_path):
    c = calibrated
    inputs = {name: Path(c[name]).read_bytes() for name in ("log", "tcp", "learned_file", "path")}
    code, out, err = cli(*fit_argv(c, tmp_path / "ff.npz", "--calibration-log", c["log"], "--calibration-sensor-log", c["tcp"], "--sensor-unit", "mm"))
    assert code == 0, err
    assert err == ""  # the path was learned from the tracker: no warning
    run, measurement = pl.io.read_log(c["log"]), pl.io.read_tcp_log(c["tcp"], unit="mm")
    deflection = static_deflection(measurement, run, c["robot"].kinematics)
    offsets = 1e3 * np.linalg.norm(deflection.offset, axis=1)
    assert deflection.n_rests == 6 and 0.1 < offsets.mean() < 5.0  # the r3's gears: about a millimetre
    assert f"calibration: 6 rests in {c['log']} seen by {c['tcp']}: deflection {offsets.mean():.3f} mm on average, {offsets.max():.3f} mm at most" in out
    assert "and a static term (gravity through the gears: learned from a sensor and the static calibration's 6 rests)" in out
    ff = pl.Feedforward.load(tmp_path / "ff.npz")
    expected = pl.Feedforward(n_w=7).fit([c["q"]], [c["learned"]], model=c["model"], kinematics=c["robot"].kinematics, deflection=deflection)
    assert ff.static_ == expected.static_ == "gravity"
    np.testing.assert_array_equal(ff.r_g_, expected.r_g_)
    np.testing.assert_array_equal(ff.r_0_, expected.r_0_)
    np.testing.assert_array_equal(ff.r_, expected.r_)
    without = pl.Feedforward(n_w=7).fit([c["q"]], [c["learned"]], model=c["model"], kinematics=c["robot"].kinematics)
    assert np.abs(ff.r_g_ - without.r_g_).max() > 0  # the calibration changed the static term
    assert {name: Path(c[name]).read_bytes() for name in inputs} == inputs  # nothing the user gave is modified


def test_a_sensor_log_in_the_wrong_unit_is_refused(refused, calibrated, tmp_path):
    c = calibrated  # the log is in mm: read as m, the TCP is a thousand times as far from the base
    err = refused(*fit_argv(c, tmp_path / "ff.npz", "--calibration-log", c["log"], "--calibration-sensor-log", c["tcp"]))
    assert err.startswith(f"pathlearn: error: --calibration-sensor-log: {c['tcp']}: read in m, its TCP is "), err
    assert err.endswith(" m; if it is in mm, use --sensor-unit mm\n")
    in_m = pl.io.write_tcp_log(tmp_path / "in_m.csv", pl.io.read_tcp_log(c["tcp"], unit="mm"))
    err = refused(*fit_argv(c, tmp_path / "ff.npz", "--calibration-log", c["log"], "--calibration-sensor-log", in_m, "--sensor-unit", "mm"))
    assert err.endswith("; if it is in m, use --sensor-unit m\n")
    assert not (tmp_path / "ff.npz").exists()


def test_encoder_learned_commands_are_fitted_with_a_warning(cli, calibrated, tmp_path):
    c = calibrated
    encoders = pl.learn_path(c["robot"], pl.TimeSeries(c["q"], DT), c["model"], iterations=1, progress=False).save(tmp_path / "enc.npz")
    argv = ("fit", c["path"], encoders, "--model", c["model_file"], "--robot", c["robot_file"], "-o", tmp_path / "ff.npz")
    code, out, err = cli(*argv, "--calibration-log", c["log"], "--calibration-sensor-log", c["tcp"], "--sensor-unit", "mm")
    assert code == 0, err
    assert err.startswith(f"pathlearn: warning: {encoders}: learned from the encoders, whose commands carry no static deflection")
    assert "(gravity through the gears: the static calibration's 6 rests)" in out


def test_a_rest_the_sensor_lost_is_left_out_with_a_warning(cli, calibrated, tmp_path):
    c = calibrated
    m = pl.io.read_tcp_log(c["tcp"], unit="mm")
    table = read_commands(c["motion"])
    last = table[-1, 1:]
    resting = np.flatnonzero(np.all(table[:, 1:] == last, axis=1))  # the last rest, in the controller's time
    start = m.time[0] + (resting[0] * DT - 0.05)  # the tracker's clock starts near the run's (offset 40 s, its first sample)
    blind = pl.io.write_tcp_log(tmp_path / "blind.csv", pl.TcpMeasurement(m.time[m.time < start], m.position[m.time < start]))
    code, out, err = cli(*fit_argv(c, tmp_path / "ff.npz", "--calibration-log", c["log"], "--calibration-sensor-log", blind))
    assert code == 0, err
    assert "calibration: 5 rests in" in out
    assert f"pathlearn: warning: 1 of the 6 rests in {c['log']} left out: fewer than 20 rows the sensor saw from 0.3 s after the robot stopped" in err


def test_the_calibration_log_in_degrees_and_with_other_column_names(cli, calibrated, tmp_path):
    c = calibrated
    run = pl.io.read_log(c["log"])
    named = pl.io.write_log(tmp_path / "named_deg.csv", run, degrees=True, columns={"command": "cmd_{}", "measured": "act_{}", "true": "link_{}"})
    path_deg = tmp_path / "path_deg.csv"
    rows = np.loadtxt(c["path"], delimiter=",", skiprows=1)
    path_deg.write_text("\n".join(["time," + ",".join(Q), *(",".join(repr(float(v)) for v in (r[0], *np.degrees(r[1:]))) for r in rows)]) + "\n")
    argv = ("fit", path_deg, c["learned_file"], "--model", c["model_file"], "--robot", c["robot_file"], "-o", tmp_path / "ff.npz", "--degrees")
    spec = "command=cmd_{},measured=act_{},true=link_{}"
    code, out, err = cli(*argv, "--calibration-log", named, "--calibration-columns", spec, "--calibration-sensor-log", c["tcp"], "--sensor-unit", "mm")
    assert code == 0, err
    assert "calibration: 6 rests in" in out


def test_calibration_flags_go_together_and_need_the_robots_kinematics(refused, calibrated, tmp_path):
    c = calibrated
    out = tmp_path / "ff.npz"
    log, tcp = ("--calibration-log", c["log"]), ("--calibration-sensor-log", c["tcp"])
    assert refused(*fit_argv(c, out, *log)) == (
        "pathlearn: error: --calibration-sensor-log: a static calibration needs both the robot's log of the calibration motion (--calibration-log) "
        "and the sensor's log of it (--calibration-sensor-log); got only --calibration-log\n"
    )
    assert "--calibration-log: a static calibration needs both" in refused(*fit_argv(c, out, *tcp))
    assert (
        refused(*fit_argv(c, out, "--sensor-unit", "mm")) == "pathlearn: error: --sensor-unit: names how to read --calibration-sensor-log, which is not given\n"
    )
    assert "--calibration-columns: names how to read --calibration-log" in refused(*fit_argv(c, out, "--calibration-columns", "time=t"))
    no_robot = ("fit", c["path"], c["learned_file"], "--model", c["model_file"], "-o", out, *log, *tcp)
    assert refused(*no_robot) == (
        "pathlearn: error: --robot: the static calibration (--calibration-log) is seen through the robot's kinematics: "
        "it needs a robot file with [kinematics] (--robot)\n"
    )
    bare = rsi_robot_file(tmp_path / "kr.toml", home=pl.sim.ManutecR3().home.tolist())  # limits and home, no [kinematics]
    model4 = pl.JointModels(dt=0.016, command_dt=0.004, n_t=c["model"].n_t, g=c["model"].g, g0=c["model"].g0, noise_std=c["model"].noise_std)
    path4, q4 = write_path(tmp_path / "p4.csv", 0.004)
    commands4 = pl.io.write_commands(tmp_path / "c4.csv", q4, 0.004)
    argv4 = ("fit", path4, commands4, "--model", model4.save(tmp_path / "m4.npz"), "--robot", bare, "-o", out, *log, *tcp)
    assert f"it needs [kinematics] in the robot file, which {bare} has not" in refused(*argv4)
    assert not out.exists()


def test_bad_calibration_files_are_one_line_errors_naming_the_flag_or_file(refused, calibrated, tmp_path):
    c = calibrated
    out = tmp_path / "ff.npz"

    def fit(log, tcp, *extra):
        return refused(*fit_argv(c, out, "--calibration-log", log, "--calibration-sensor-log", tcp, "--sensor-unit", "mm", *extra))

    assert "--calibration-log: no such file" in fit(tmp_path / "none.csv", c["tcp"])
    assert "--calibration-sensor-log: no such file" in fit(c["log"], tmp_path / "none.csv")
    (tmp_path / "notcp.csv").write_text("time,a,b\n0,1,2\n1,1,2\n")
    err = fit(c["log"], tmp_path / "notcp.csv")
    assert (
        err
        == f"pathlearn: error: {tmp_path / 'notcp.csv'}: no column 'x'; the file's columns are 'time', 'a', 'b'; a sensor log has time, x, y, z[, qw, qx, qy, qz]\n"
    )
    named = pl.io.write_log(tmp_path / "named.csv", pl.io.read_log(c["log"]), columns={"command": "cmd_{}", "measured": "act_{}"})
    assert "name the file's columns with --calibration-columns, e.g. --calibration-columns 'time=t" in fit(named, c["tcp"])
    assert "--calibration-columns: unknown key 'speed'" in fit(c["log"], c["tcp"], "--calibration-columns", "speed=v")
    five = pl.io.write_log(tmp_path / "five.csv", pl.Run(dt=DT, command=np.zeros((50, 5)), measured=np.zeros((50, 5))))
    assert f"--calibration-log: {five}: 5 joints (command_1 .. command_5), the robot's kinematics ({c['robot_file']}) has 6" in fit(five, c["tcp"])
    # the identification's log: its commands never rest
    robot = c["robot"]
    moving = pl.io.write_log(tmp_path / "moving.csv", robot.execute(pl.training_motion(robot, period=0.016)))
    err = fit(
        moving, pl.io.write_tcp_log(tmp_path / "moving_tcp.csv", pl.sim.LaserTracker(robot.kinematics, seed=1).measure(pl.io.read_log(moving)), unit="mm")
    )
    assert err.startswith(f"pathlearn: error: --calibration-log: {moving}: no rest with 20 valid sensed rows 0.3 s after its command stopped"), err
    assert err.endswith("; is it the log of the motion of pathlearn calibration?\n")
    # the tracker's log of another run: the alignment finds no match
    other = pl.io.write_tcp_log(tmp_path / "other_tcp.csv", pl.io.read_tcp_log(tmp_path / "moving_tcp.csv", unit="mm"), unit="mm")
    err = fit(c["log"], other)  # the alignment sees that it is another motion
    assert err.startswith(f"pathlearn: error: --calibration-sensor-log: {other}: the sensed TCP moves over 0.0"), err
    assert err.endswith("or not a measurement of this run; the sensor's positions must be in m\n"), err
    m = pl.io.read_tcp_log(c["tcp"], unit="mm")
    shifted = pl.io.write_tcp_log(tmp_path / "shifted_tcp.csv", pl.TcpMeasurement(m.time, m.position + [0.03, 0.0, 0.0]), unit="mm")  # 3 cm off the base frame
    err = fit(c["log"], shifted)
    assert err.startswith(f"pathlearn: error: --calibration-sensor-log: {shifted}: at the rest "), err
    assert f" s after the first row of {c['log']} the encoders' TCP and the sensor's differ by " in err
    assert err.endswith(
        " mm, more than gravity bends a robot's gears (20 mm): is the sensor's log of this run, in the robot's base frame, in the unit of --sensor-unit?\n"
    )
    assert not out.exists()


# ------------------------------------------------------------------------------ pathlearn calibration
def test_poses_of_a_file_in_degrees_give_the_motion_of_the_same_poses_in_rad(cli, robot_file, tmp_path):
    robot = pl.load_robot(robot_file)
    poses = calibration_poses(robot, 3, seed=5)
    rad, deg = write_poses(tmp_path / "poses.csv", poses), write_poses(tmp_path / "poses_deg.csv", poses, degrees=True)
    before = deg.read_bytes()
    code, out, _ = cli("calibration", "--robot", robot_file, "--poses", rad, "-o", tmp_path / "rad.csv", "--dwell", "0.5", "--speed-fraction", "0.3")
    assert code == 0 and f"wrote {tmp_path / 'rad.csv'}: rests of 0.5 s at the 3 poses of {rad}, " in out
    expected = calibration_motion(robot, poses, dwell=0.5, speed_fraction=0.3)
    np.testing.assert_array_equal(read_commands(tmp_path / "rad.csv")[:, 1:], expected)
    argv = ("calibration", "--robot", robot_file, "--poses", deg, "--dwell", "0.5", "--speed-fraction", "0.3", "--degrees")
    assert cli(*argv, "-o", tmp_path / "deg.csv")[0] == 0
    written = read_commands(tmp_path / "deg.csv")[:, 1:]
    np.testing.assert_allclose(np.radians(written), expected, rtol=0, atol=1e-12)  # written in degrees, too
    np.testing.assert_allclose(written[0], np.degrees(poses[0]), rtol=1e-15)
    assert deg.read_bytes() == before


def test_random_poses_and_their_options(cli, robot_file, tmp_path):
    robot = pl.load_robot(robot_file)
    code, out, err = cli("calibration", "--robot", robot_file, "-o", tmp_path / "m.csv", "--random", "4", "--seed", "7", "--spread", "0.3")
    assert code == 0 and err == ""
    assert "rests of 0.6 s at 4 random poses (--seed 7, --spread 0.3)" in out
    expected = calibration_motion(robot, calibration_poses(robot, 4, spread=0.3, seed=7))
    np.testing.assert_array_equal(read_commands(tmp_path / "m.csv")[:, 1:], expected)
    assert cli("calibration", "--robot", robot_file, "-o", tmp_path / "default.csv")[0] == 0  # 80 poses by default
    np.testing.assert_array_equal(read_commands(tmp_path / "default.csv")[:, 1:], calibration_motion(robot, calibration_poses(robot)))


def test_random_poses_for_a_real_controller_get_a_warning(cli, tmp_path):
    robot_file = rsi_robot_file(tmp_path / "kr.toml", home=pl.sim.ManutecR3().home.tolist())
    code, _, err = cli("calibration", "--robot", robot_file, "-o", tmp_path / "m.csv", "--random", "3")
    assert code == 0
    assert (
        err == f"pathlearn: warning: {robot_file} is a real controller: random poses may hit the cell or leave the sensor's sight; give your own with --poses\n"
    )


def test_nothing_is_overwritten_without_force(cli, refused, robot_file, tmp_path):
    out = tmp_path / "motion.csv"
    out.write_text("mine\n")
    assert "-o: " in refused("calibration", "--robot", robot_file, "-o", out, "--random", "2")
    assert out.read_text() == "mine\n"
    assert cli("calibration", "--robot", robot_file, "-o", out, "--random", "2", "--force")[0] == 0
    assert out.read_text().startswith("time,command_1,")


def test_bad_inputs_are_one_line_errors_naming_the_flag(refused, robot_file, tmp_path):
    out = tmp_path / "m.csv"
    poses = write_poses(tmp_path / "poses.csv", calibration_poses(pl.load_robot(robot_file), 2))

    def calibration(*extra):
        return refused("calibration", "--robot", robot_file, "-o", out, *extra)

    assert calibration("--random", "0") == "pathlearn: error: --random: expected an integer >= 1, got 0\n"
    assert calibration("--seed", "-1") == "pathlearn: error: --seed: expected a seed, an integer >= 0, got -1\n"
    assert calibration("--spread", "1.5") == "pathlearn: error: --spread: expected a share of the joints' half ranges in (0, 1], got 1.5\n"
    assert calibration("--spread", "0") == "pathlearn: error: --spread: expected a finite number > 0, got 0.0\n"
    assert calibration("--speed-fraction", "2") == "pathlearn: error: --speed-fraction: expected a share of the limits in (0, 1], got 2.0\n"
    assert calibration("--dwell", "nan") == "pathlearn: error: --dwell: expected a finite number > 0, got nan\n"
    assert calibration("--dwell", "0.4") == (
        "pathlearn: error: --dwell: rests of 0.4 s are too short for pathlearn fit, which averages each rest from 0.3 s after the robot stopped "
        "over at least 20 rows of 8 ms; expected at least 0.464 s\n"
    )
    for flag, value in (("--random", "3"), ("--seed", "1"), ("--spread", "0.2")):
        assert (
            calibration("--poses", poses, flag, value) == f"pathlearn: error: {flag}: applies to random poses, but --poses gives the poses; give one of them\n"
        )
    assert "--robot: no such file" in refused("calibration", "--robot", tmp_path / "none.toml", "-o", out)
    assert "-o: expected a file ending in .csv" in refused("calibration", "--robot", robot_file, "-o", tmp_path / "m.txt")
    assert "--poses: no such file" in calibration("--poses", tmp_path / "none.csv")
    (tmp_path / "nojoints.csv").write_text("a,b\n1,2\n")
    assert calibration("--poses", tmp_path / "nojoints.csv") == (
        f"pathlearn: error: {tmp_path / 'nojoints.csv'}: no column 'q_1'; the file's columns are 'a', 'b'; "
        "a pose file has one pose per row in columns q_1 .. q_n (rad, or degrees with --degrees)\n"
    )
    (tmp_path / "empty.csv").write_text(",".join(Q) + "\n")
    assert "empty.csv: no data row, expected at least one pose" in calibration("--poses", tmp_path / "empty.csv")
    five = tmp_path / "five.csv"
    five.write_text("q_1,q_2,q_3,q_4,q_5\n0,0,0,0,0\n")
    assert calibration("--poses", five) == f"pathlearn: error: {five}: 5 joint columns (q_1 .. q_5), expected 6, one per joint of the robot ({robot_file})\n"
    far = calibration_poses(pl.load_robot(robot_file), 3)
    far[2, 1] = 3.0
    err = calibration("--poses", write_poses(tmp_path / "far.csv", far))
    assert err.startswith(f"pathlearn: error: {tmp_path / 'far.csv'}: line 4, column 'q_2': 3 rad is above the joint's position limits [")
    assert "--degrees" not in err
    degrees = write_poses(tmp_path / "deg.csv", calibration_poses(pl.load_robot(robot_file), 3), degrees=True)
    assert calibration("--poses", degrees).endswith("; in degrees the file's angles would be within the position limits: if it is in degrees, use --degrees\n")
    assert not out.exists()


def test_help_ends_with_an_example(help_text):
    lines = help_text("calibration").rstrip().splitlines()
    assert lines[-2] == "example:" and lines[-1] == "  pathlearn calibration --robot robot.toml --poses poses.csv -o calibration.csv"
    text = " ".join(help_text("calibration").split())
    assert "Random poses are for a free workspace or the simulator: in a real cell give poses of your own" in text


def test_the_readmes_calibration_commands_parse():
    """The README's commands of the static calibration name verbs and flags that exist."""
    import re
    import shlex

    from pathlearn.cli import build_parser

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    block = next(b for b in re.findall(r"```sh\n(.*?)```", readme, re.S) if "pathlearn calibration" in b)
    commands = [shlex.split(line, comments=True) for line in block.replace("\\\n", " ").splitlines() if line.strip()]
    assert [c[1] for c in commands] == ["calibration", "execute", "fit"]
    for argv in commands:
        build_parser().parse_args(argv[1:])  # argparse exits on an unknown flag
    assert "--calibration-sensor-log" in commands[2]
