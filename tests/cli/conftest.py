"""Helpers of the command-line tests: a ``kind = "sim"`` robot file and a call of ``main`` that
returns its exit code and output."""

from __future__ import annotations

import numpy as np
import pytest

from pathlearn.cli import main

#: A simulated r3 at 8 ms, the paper's command period (tests/io writes robot files the same way).
SIM_TOML = """\
[robot]
name = "r3"
joints = 6
dt = 0.008
[connection]
kind = "sim"
"""


@pytest.fixture
def robot_file(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text(SIM_TOML)
    return path


@pytest.fixture
def cli(capsys):
    """``cli(*argv) -> (code, out, err)``: main's exit code and what it printed."""

    def call(*argv):
        code = main([str(a) for a in argv])
        captured = capsys.readouterr()
        return code, captured.out, captured.err

    return call


@pytest.fixture
def refused(cli):
    """``refused(*argv) -> err``: main exits 2 with one line on stderr starting ``pathlearn: error:``."""

    def call(*argv):
        code, _, err = cli(*argv)
        assert code == 2, err
        assert len(err.splitlines()) == 1 and err.startswith("pathlearn: error: "), err
        return err

    return call


@pytest.fixture
def help_text(capsys):
    def call(verb):
        with pytest.raises(SystemExit) as exit_:
            main([verb, "--help"])
        assert exit_.value.code == 0
        return capsys.readouterr().out

    return call


def in_degrees(source, out):
    """A copy of the CSV table ``source`` at ``out`` with every column but ``time`` in degrees
    (a joint path, a command file)."""
    rows = [line.split(",") for line in source.read_text().splitlines()]
    assert rows[0][0] == "time"
    body = [",".join([r[0], *(repr(float(np.degrees(float(v)))) for v in r[1:])]) for r in rows[1:]]
    out.write_text("\n".join([",".join(rows[0]), *body]) + "\n")
    return out


def read_commands(path) -> np.ndarray:
    """The ``time, command_i`` CSV as an array (rows, 1 + n_joints)."""
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
