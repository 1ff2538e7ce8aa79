"""A tiny study shared by the study tests: two robots, short paths, two learning iterations.

Its serial run (in this process) is made once per session; the cluster and command-line tests
compare against it.
"""

from __future__ import annotations

import copy

import pytest

import pathlearn as pl

#: 2 robots x 3 paths x 3 methods = 18 jobs; the line is out of the arm's reach, so its three
#: jobs per robot fail (and are recorded).
TINY = {
    "study": {"name": "tiny", "methods": ["eq4", "ours", "learn"]},
    "robot": {"payload": [5.0, 25.0]},
    "learning": {"iterations": 2},
    "training": {"shape": "circle", "size": 0.05, "speed": 0.3},
    "paths": [
        {"shape": "circle", "size": 0.05, "speed": [0.2, 0.4]},
        {"shape": "line", "size": 0.2, "speed": 0.3, "region": [3.0, 0.0, 0.5]},
    ],
}
N_JOBS, N_FAILED = 18, 6


@pytest.fixture
def tiny():
    """A fresh copy of :data:`TINY`."""
    return copy.deepcopy(TINY)


@pytest.fixture(scope="session")
def serial(tmp_path_factory):
    """(table, out folder) of TINY run in this process into a results folder."""
    out = tmp_path_factory.mktemp("serial")
    return pl.study.run(copy.deepcopy(TINY), out=out, progress=False), out


def without_wall_times(table):
    """``table`` without the columns that measure time (they differ between runs of a job)."""
    return table.drop(columns=list(pl.study.WALL_COLUMNS))
