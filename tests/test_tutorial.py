"""The README's tutorial "Your own robot" runs as written, on a copy of examples/: on the robot
file's simulated r3, and with its [connection] changed to the simulated KUKA RSI and ABB EGM
controllers (a fresh controller for each verb that moves the robot, as a robot program is
started again for each session); the feedforward's commands beat the plain path by 20x."""

from __future__ import annotations

import json
import re
import shlex
import shutil
import socket
from contextlib import nullcontext
from pathlib import Path

import pytest

import pathlearn as pl
from pathlearn.cli import main
from pathlearn.robots.testing import EgmController, RsiController

ROOT = Path(__file__).resolve().parents[1]
#: Verbs that move the robot: with a controller, each runs against a freshly started one.
MOVING = ("execute", "learn")


def tutorial_commands() -> list[list[str]]:
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("### Tutorial: from a robot file to corrected commands") :]
    block = re.search(r"```sh\n(.*?)```", section, re.S)
    assert block is not None, "the tutorial has no sh block"
    commands = [shlex.split(line) for line in block.group(1).strip().splitlines()]
    assert all(argv[0] == "pathlearn" for argv in commands)
    return [argv[1:] for argv in commands]


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("kind", ["sim", "rsi", "egm"])
def test_the_tutorial_runs_as_written(kind, tmp_path, monkeypatch, capsys):
    folder = tmp_path / "tutorial"
    shutil.copytree(ROOT / "examples", folder, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.chdir(folder)
    port = free_port()
    if kind != "sim":
        robot_file = folder / "robot.toml"
        text = robot_file.read_text()
        assert 'kind = "sim"' in text
        robot_file.write_text(text.replace('kind = "sim"', f'kind = "{kind}"\nport = {port}\nhost = "127.0.0.1"'))
    description = pl.io.read_robot(folder / "robot.toml")
    assert description.kind == kind
    assert description.home is not None and abs(description.home - pl.sim.ManutecR3().home).max() < 1e-12
    controller = {"rsi": RsiController, "egm": EgmController}.get(kind)
    for argv in tutorial_commands():
        if controller is not None and argv[0] == "learn":
            argv = [*argv, "--iterations", "6"]  # a controller session is slower than the sim
        # the controller's r3 starts at its own home, which is the file's (the controller verb cannot set another start)
        running = controller(pl.sim.ManutecR3(dt=description.dt), port) if controller and argv[0] in MOVING else nullcontext()
        with running:
            code = main(argv)
        captured = capsys.readouterr()
        assert code == 0, f"pathlearn {shlex.join(argv)}: exit {code}\n{captured.err}"
    plain = json.loads((folder / "plain" / "errors.json").read_text())["mean"]["pose_mm"]
    corrected = json.loads((folder / "corrected" / "errors.json").read_text())["mean"]["pose_mm"]
    assert plain > 5.0, plain  # the rectangle without correction: millimetres behind
    assert corrected < plain / 20, (plain, corrected)
    assert pl.LearnResult.load(folder / "learned.npz").n_iterations >= 1


def test_the_example_paths_are_what_make_paths_writes(tmp_path):
    import runpy

    make_paths = runpy.run_path(str(ROOT / "examples" / "make_paths.py"))
    make_paths["main"](tmp_path)
    for name in ("path.csv", "newpath.csv"):
        assert (tmp_path / name).read_bytes() == (ROOT / "examples" / name).read_bytes(), name
