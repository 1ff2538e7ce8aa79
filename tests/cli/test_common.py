"""What the verbs share (pathlearn.cli._common): the library's messages in the command line's
terms, unreadable inputs and missing optional dependencies as one-line errors (exit 2)."""

from __future__ import annotations

from pathlib import Path

import pytest

import pathlearn as pl
from pathlearn.cli._common import in_file_terms, note, robot_terms

from .test_apply import DT, write_path


@pytest.mark.parametrize(
    "library, kwargs, told",
    [
        (
            "commands: sample 9, joint 2 is 3 rad, above position_max 2 rad",
            {"dt": 0.004, "column": "command_{}"},
            "commands: joint 3 (column command_3) at time 0.036 s is 3 rad, above position_max 2 rad",
        ),
        (
            "commands: the speed from sample 29 to 30 on joint 0 is 6 rad/s, above the limit 5 rad/s",
            {"dt": 0.008, "start": 10.0, "column": "q_{}"},
            "commands: the speed from time 10.232 s to 10.24 s on joint 1 (column q_1) is 6 rad/s, above the limit 5 rad/s",
        ),
        (
            "c: the acceleration from rest at sample 0 to sample 1 on joint 5 is 9",
            {"dt": 0.004},
            "c: the acceleration from rest at time 0 s to 0.004 s on joint 6 is 9",
        ),
        ("identify: joints [0, 3] chose n_g = 3, the top of the search", {}, "identify: joints 1, 4 chose n_g = 3, the top of the search"),
        ("y: joint 0 never moved", {}, "y: joint 1 never moved"),
        ("sample 7, joint 1 is nan", {}, "sample 7, joint 2 is nan"),  # without a period the samples stay
    ],
)
def test_library_messages_count_joints_from_1_and_samples_as_times(library, kwargs, told):
    assert in_file_terms(library, **kwargs) == told


def test_the_notes_of_the_limits_name_the_flag_and_count_joints_from_1():
    assert note("clamped 12 samples of joints [0, 5] to max_deviation", dt=0.004) == "clamped 12 samples of joints 1, 6 to --max-deviation"
    assert note("correction reduced up to 4x near samples 3-905 of joints [2] for the speed/acceleration limits", dt=0.004, start=1.0) == (
        "correction reduced up to 4x near times 1.012-4.62 s of joint 3 for the speed/acceleration limits"
    )
    assert note("joints [2] kept at the base commands: no step fits their speed/acceleration limits", dt=0.004).startswith("joint 3 kept")
    assert note("no step fits the speed/acceleration limits on joints [1]", dt=0.004).endswith("on joint 2")


def test_what_the_robot_said_counts_joints_and_axes_from_1():
    said = "KukaRsi: no valid packet within 10 s (last problem: the controller's axis 2 is 0.1 rad from its set point)"
    assert robot_terms(said) == "KukaRsi: no valid packet within 10 s (last problem: the controller's axis 3 is 0.1 rad from its set point)"
    assert robot_terms("the simulated robot refused the set point: command (cycle 7): joint 0 is 3 rad") == (
        "the simulated robot refused the set point: command (cycle 7): joint 1 is 3 rad"
    )
    assert robot_terms("RSI: the correction on A3 is 1 rad") == "RSI: the correction on A3 is 1 rad"  # KUKA's names count from 1 already


def test_a_failure_of_the_robot_counts_joints_from_1(cli, robot_file, tmp_path, monkeypatch):
    from pathlearn.robots.adapter import ControllerError

    def execute(self, commands):
        raise ControllerError("KukaRsi: the safety layer stopped the motion: speed: joint 4 is 3 rad/s")

    monkeypatch.setattr(pl.sim.ManutecR3, "execute", execute)
    path, q = write_path(tmp_path / "path.csv", DT)
    commands = pl.io.write_commands(tmp_path / "c.csv", q, DT)
    code, _, err = cli("execute", commands, "--robot", robot_file, "-o", tmp_path / "log.csv", "--no-progress")
    assert code == 1 and err == "pathlearn: error: the robot failed: KukaRsi: the safety layer stopped the motion: speed: joint 5 is 3 rad/s\n"


def unreadable(monkeypatch, victim: Path):
    """Reading ``victim`` raises PermissionError, as a file of mode 000 would for a user (the
    tests run as root, who may read anything)."""
    original = Path.open

    def open_(self, *args, **kwargs):
        if Path(self) == victim:
            raise PermissionError(13, "Permission denied", str(self))
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Path, "open", open_)


def test_an_unreadable_input_is_a_bad_input_naming_it(refused, robot_file, tmp_path, monkeypatch):
    path, q = write_path(tmp_path / "path.csv", DT)
    log = pl.io.write_log(tmp_path / "log.csv", pl.Run(dt=DT, command=q, measured=q))
    unreadable(monkeypatch, log)
    assert refused("identify", log, "-o", tmp_path / "m.npz") == f"pathlearn: error: log: cannot read {log}: Permission denied\n"
    unreadable(monkeypatch, path)
    err = refused("apply", path, "--robot", robot_file, "-o", tmp_path / "c.csv")
    assert err == f"pathlearn: error: path: cannot read {path}: Permission denied\n"
    unreadable(monkeypatch, robot_file)
    assert (
        refused("apply", path, "--robot", robot_file, "-o", tmp_path / "c.csv") == f"pathlearn: error: --robot: cannot read {robot_file}: Permission denied\n"
    )
    assert not (tmp_path / "m.npz").exists() and not (tmp_path / "c.csv").exists()


def test_parquet_without_pyarrow_says_what_to_install(refused, robot_file, tmp_path, without):
    path, q = write_path(tmp_path / "path.csv", DT)
    log = pl.io.write_log(tmp_path / "log.parquet", pl.Run(dt=DT, command=q, measured=q))
    without("pyarrow")
    hint = 'Parquet files need pyarrow: pip install "pathlearn[parquet]" (or pip install pyarrow), or use a .csv file'
    assert refused("excitation", "--robot", robot_file, "-o", tmp_path / "m.parquet") == f"pathlearn: error: -o: {hint}\n"
    assert refused("identify", log, "-o", tmp_path / "m.npz") == f"pathlearn: error: log: {hint}\n"
    assert refused("apply", path, "--robot", robot_file, "-o", tmp_path / "c.pq") == f"pathlearn: error: -o: {hint}\n"
    assert not list(tmp_path.glob("m.*")) and not (tmp_path / "c.pq").exists()


def test_a_urdf_robot_without_yourdfpy_says_what_to_install(refused, tmp_path, without):
    (tmp_path / "arm.urdf").write_text("<robot name='arm'/>\n")
    robot_file = tmp_path / "arm.toml"
    robot_file.write_text('[robot]\njoints = 6\ndt = 0.004\n[kinematics]\nurdf = "arm.urdf"\n[connection]\nkind = "sim"\n')
    without("yourdfpy")
    err = refused("excitation", "--robot", robot_file, "-o", tmp_path / "m.csv")
    assert err == (
        f'pathlearn: error: --robot: {robot_file}: [kinematics].urdf: reading a URDF needs the parser yourdfpy: pip install "pathlearn[urdf]" '
        "(or pip install yourdfpy)\n"
    )
