"""``pathlearn demo``: the paper's experiments (sections 2-3) on the simulated Manutec r3.

:func:`run_demo` is a thin layer over the public API; it returns every number in the JSON
layout of the demo (``table1``, ``table2``, ``true``, ``runtime_s``, ``paper``, ...) together
with the runs that the figures are drawn from.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .. import metrics
from ..feedforward import Feedforward
from ..identification import identify, training_motion
from ..learning import learn_path, within_limits
from ..sim import ManutecR3
from . import experiments as ex
from ._progress import stage
from .paper import PAPER
from .table3 import Table3Result, run_table3


#: s, the learning period: twice the 8 ms command period, as in the paper (sect. 2.1)
LEARNING_PERIOD = 0.016


@dataclass
class DemoResult:
    """Everything the demo measured: ``results`` (JSON-ready) and the data behind the figures."""

    results: dict
    kinematics: object
    dt: float
    table1_learning: object
    training_q_des: np.ndarray
    training_run: object
    table2_errors: list = field(default_factory=list)  # (row dict, q_des, PathErrors without, with feedforward)
    table3: Table3Result | None = None


def _errors(kinematics, q_des, run):
    """(encoder errors, true errors) of a run against ``q_des``."""
    return metrics.path_errors(kinematics, q_des, run.measured), metrics.path_errors(kinematics, q_des, run.true)


def run_demo(*, seed: int = 0, quick: bool = False, progress: bool = True) -> DemoResult:
    """Run the paper (Tables 1-3) on the simulated robot.

    Parameters
    ----------
    seed : int, seed of the robot's measurement noise and the identification excitation
    quick : bool, fewer learning iterations (5 instead of 20), for tests
    progress : bool, print stages and progress bars to stderr
    """
    start = time.perf_counter()
    iterations = 5 if quick else 20
    robot = ManutecR3(seed=seed)
    kin = robot.kinematics
    n_stages = 6

    stage("", 1, n_stages, "identifying the joint models from a slow motion with excitation", progress)
    ident_run = robot.execute(training_motion(robot, period=LEARNING_PERIOD, seed=seed))
    model = identify(ident_run.command, ident_run.measured, dt=ident_run.dt, period=LEARNING_PERIOD)

    stage("", 2, n_stages, f"learning the commands of Table 1's circle ({iterations} iterations)", progress)
    _, q1 = ex.joint_path(robot, ex.TABLE1_PATH, 375)
    learned1 = learn_path(robot, q1, model, iterations=iterations, progress=progress)

    stage("", 3, n_stages, f"training the feedforward on Table 2's first path ({iterations} iterations)", progress)
    _, q_train = ex.joint_path(robot, ex.TRAINING_PATH, 500)
    learned_train = learn_path(robot, q_train, model, iterations=iterations, progress=progress)
    ff = Feedforward(n_w=7).fit(q_train, learned_train.commands, model=model)

    stage("", 4, n_stages, "Table 1: without learning, modified commands, feedforward", progress)
    limited = []

    def feedforward_run(q, label):
        u, notes = within_limits(q, ff.apply(q), robot.limits, robot.dt)
        limited.extend(f"{label}: {note}" for note in notes)
        return robot.execute(u)

    ff1_run = feedforward_run(q1, "Table 1")
    table1, table1_true = {}, {}
    for column, run in (("without", learned1.runs[0]), ("commands", learned1.best_run), ("feedforward", ff1_run)):
        enc, true = _errors(kin, q1, run)
        table1[column], table1_true[column] = enc.table(), true.table()

    stage("", 5, n_stages, "Table 2: every path without and with the feedforward", progress)
    table2, table2_true, table2_errors = [], [], []
    for name, (_, _, speeds) in ex.TABLE2_PATHS.items():
        for speed in speeds:
            _, q = ex.joint_path(robot, name, speed)
            without, with_ff = robot.execute(q), feedforward_run(q, f"{name} at {speed} mm/s")
            (e0, t0), (e1, t1) = _errors(kin, q, without), _errors(kin, q, with_ff)
            row = {"path": name, "speed_mm_s": speed}
            table2.append({**row, "without_mm": e0.table()["pose_mm"], "feedforward_mm": e1.table()["pose_mm"]})
            table2_true.append({**row, "without_mm": t0.table()["pose_mm"], "feedforward_mm": t1.table()["pose_mm"]})
            table2_errors.append((table2[-1], q, e0, e1))

    stage("", 6, n_stages, "Table 3: contour tracking in contact, verified with the compliant sensor", progress)
    table3 = run_table3(model, parameters=robot.parameters, seed=seed, quick=quick, progress=progress)

    results = {
        "table1": table1,
        "table2": table2,
        "true": {"table1": table1_true, "table2": table2_true},
        # gear deflection under gravity at rest at the start of Table 1's circle, which the motor
        # encoders cannot see: a static part of every true error
        "static_deflection_mm": float(np.linalg.norm(kin.position(learned1.runs[0].true[0]) - kin.position(learned1.runs[0].measured[0])) * 1e3),
        "table3": table3.results["table3"],
        "force_terms": table3.results["force_terms"],
        "paper": PAPER,
        "model": {
            "dt_s": model.dt,
            "n_t": [int(v) for v in model.n_t],
            "n_g": [int(v) for v in model.n_g],
            "noise_std_mrad": [float(v) * 1e3 for v in model.noise_std],
        },
        "learning": {
            "table1": _history(learned1),
            "training_path": _history(learned_train),
        },
        "feedforward": {"n_w": 7, "trained_on": f"{ex.TRAINING_PATH} at 500 mm/s", "limited": limited},
        "contact": {key: table3.results[key] for key in ("setup", "figure7")},
        "seed": seed,
        "quick": quick,
        "runtime_s": time.perf_counter() - start,
    }
    return DemoResult(
        results=results,
        kinematics=kin,
        dt=robot.dt,
        table1_learning=learned1,
        training_q_des=q_train,
        training_run=learned_train.runs[0],
        table2_errors=table2_errors,
        table3=table3,
    )


def _history(learned) -> dict:
    """Per execution: pose and path error [mm] (encoders) and whether it became the best."""
    return {
        "pose_mm": [it.cartesian.pose_mean * 1e3 for it in learned.history],
        "path_mm": [it.cartesian.path_mean * 1e3 for it in learned.history],
        "accepted": [bool(it.accepted) for it in learned.history],
        "best_iteration": int(learned.best_iteration),
        "stop_reason": learned.stop_reason,
    }
