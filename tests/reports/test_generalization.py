"""The suite of paths beyond the paper (:mod:`pathlearn.reports.generalization`), and the
benchmark that runs all of it still running on it."""

import contextlib
import importlib.util
import io
import sys
from pathlib import Path

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.reports.generalization import MAX_USE, SUITE, TRAIN_PAYLOAD, joints_of, limit_use, robot_for

BENCHMARK = Path(__file__).parents[2] / "benchmarks" / "bench_generalization.py"


def test_the_suite_test_set_first_and_its_names():
    groups = [c.group for c in SUITE]
    assert groups == ["test"] * 10 + ["validation"] * 8
    assert len({c.name for c in SUITE}) == len(SUITE)
    # the benchmark's names from before the suite moved: shape, speed and a payload other than 15 kg
    assert SUITE[0].name == "vertical circle (xz) r 150 mm, front, 300 mm/s"
    assert SUITE[8].name == "rectangle (xz) 250x200 mm, upside, 300 mm/s, 5 kg"
    assert SUITE[14].name == "V circle r 150 mm, 350 mm/s, 5 kg"
    assert {c.payload for c in SUITE} == {5.0, TRAIN_PAYLOAD, 25.0}


def test_each_path_has_a_robot_of_its_own_seed():
    robot = robot_for(8, 2, SUITE[8].payload)
    assert robot.parameters.seed == 3008 and robot.parameters.payload_mass == 5.0
    assert robot_for(0, 0).parameters.seed == 1000 and robot_for(0, 0).parameters.payload_mass == TRAIN_PAYLOAD


def test_limit_use_of_a_ramp():
    robot = pl.sim.ManutecR3()
    q = np.outer(np.arange(5) * robot.dt, robot.limits.speed / 4)  # a quarter of every speed limit, no acceleration
    v, a = limit_use(q, robot.limits, robot.dt)
    np.testing.assert_allclose(v, 0.25)
    np.testing.assert_allclose(a, 0.0, atol=1e-9)


def test_the_tilting_line_moves_the_wrist_within_the_limits():
    (i,) = [i for i, c in enumerate(SUITE) if c.shape.startswith("line, tool tilting")]
    robot = robot_for(i, 0)
    q = np.asarray(joints_of(SUITE[i], robot))
    assert np.ptp(q[:, 3]) > 0.1  # joint 4, which the paper's training path never moves
    v, a = limit_use(q, robot.limits, robot.dt)
    assert max(v.max(), a.max()) <= MAX_USE


@pytest.fixture(scope="module")
def bench_module():
    spec = importlib.util.spec_from_file_location("bench_generalization", BENCHMARK)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        del sys.modules[spec.name]


def test_the_benchmark_runs_on_the_library_suite(bench_module):
    assert bench_module.SUITE is SUITE and bench_module.robot_for is robot_for
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert bench_module.main(["--quick", "--only", "paths"]) == 0
    lines = printed.getvalue().splitlines()
    for case in SUITE:
        (line,) = [line for line in lines if f" {case.name} " in line]
        assert line.split()[0] == case.group and "OVER" not in line
