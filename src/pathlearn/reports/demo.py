"""``pathlearn demo``: the paper's experiments (sections 2-4) on the simulated Manutec r3.

:func:`run_demo` is a thin layer over the public API and returns a typed
:class:`~pathlearn.reports.results.DemoResult`. Table 3 needs only the identified model and the
robot's parameters, so it runs in a second process while Tables 1 and 2 run in this one; its
robots have their own seeds, so the numbers are those of a run in one process.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from ..feedforward import Feedforward
from ..identification import identify, training_motion
from ..learning import learn_path, within_limits
from ..metrics import path_errors
from ..sim import ManutecR3
from . import experiments as ex
from ._progress import stage
from .analysis import diagnose
from .results import DemoResult, LearnedPath, RunErrors, Table1Result, Table2Row
from .table3 import run_table3

#: s, the learning period: twice the 8 ms command period, as in the paper (sect. 2.1)
LEARNING_PERIOD = 0.016
#: Taps of the feedforward filter of eq. (4), the paper's 7.
N_W = 7
#: mm/s, speeds of Table 1's circle and of the training path (Table 2's first row).
TABLE1_SPEED, TRAINING_SPEED = 375, 500


def run_demo(*, seed: int = 0, quick: bool = False, progress: bool = True) -> DemoResult:
    """Run the paper (Tables 1-3) on the simulated robot.

    Parameters
    ----------
    seed : int, seed of the robot's measurement noise and the identification excitation
    quick : bool, fewer learning iterations (5 instead of 20), for tests
    progress : bool, print stages and progress bars to stderr

    Table 3 runs in a spawned process, which imports the caller's main module again: a script
    that calls this needs the ``if __name__ == "__main__":`` guard.
    """
    iterations = 5 if quick else 20
    robot = ManutecR3(seed=seed)
    kin = robot.kinematics
    n_stages = 7
    # spawn: a fresh interpreter, whatever threads this one has; it loads the numba cache itself
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        stage("", 1, n_stages, "identifying the joint models from a slow motion with excitation", progress)
        ident_run = robot.execute(training_motion(robot, period=LEARNING_PERIOD, seed=seed))
        model = identify(ident_run.command, ident_run.measured, dt=ident_run.dt, period=LEARNING_PERIOD)

        stage("", 2, n_stages, f"learning the commands of Table 1's circle ({iterations} iterations)", progress)
        q1 = ex.joint_path(robot, ex.TABLE1_PATH, TABLE1_SPEED)[1]
        table1_learning = LearnedPath(ex.TABLE1_PATH, TABLE1_SPEED, q1, learn_path(robot, q1, model, iterations=iterations, progress=progress))

        # started only now, when this process has compiled (and cached) the simulator's and the
        # learning's numba functions, so that a first run does not compile them twice
        stage("", 3, n_stages, "Table 3 (contour tracking in contact, verified with the compliant sensor) starts in a second process", progress)
        table3 = pool.submit(run_table3, model, parameters=robot.parameters, seed=seed, quick=quick, progress=False)

        stage("", 4, n_stages, f"training the feedforward on Table 2's first path ({iterations} iterations)", progress)
        q_train = ex.joint_path(robot, ex.TRAINING_PATH, TRAINING_SPEED)[1]
        training = LearnedPath(ex.TRAINING_PATH, TRAINING_SPEED, q_train, learn_path(robot, q_train, model, iterations=iterations, progress=progress))
        ff = Feedforward(n_w=N_W).fit(q_train, training.learned.commands, model=model)
        limited = []

        def feedforward_run(q, label):
            u, notes = within_limits(q, ff.apply(q), robot.limits, robot.dt)
            limited.extend(f"{label}: {note}" for note in notes)
            return robot.execute(u)

        def errors(q, run, encoders=None):
            """RunErrors of ``run`` against ``q``; ``encoders`` when learn_path already has them."""
            return RunErrors(path_errors(kin, q, run.measured) if encoders is None else encoders, path_errors(kin, q, run.true))

        stage("", 5, n_stages, "Table 1: without learning, modified commands, feedforward", progress)
        learned1 = table1_learning.learned
        first = learned1.runs[0]
        table1 = Table1Result(
            learning=table1_learning,
            without=errors(q1, first, learned1.history[0].cartesian),
            commands=errors(q1, learned1.best_run, learned1.history[learned1.best_iteration].cartesian),
            feedforward=errors(q1, feedforward_run(q1, "Table 1")),
            static_deflection_m=float(np.linalg.norm(kin.position(np.asarray(first.true)[0]) - kin.position(first.measured[0]))),
        )

        stage("", 6, n_stages, "Table 2: every path without and with the feedforward", progress)
        table2 = []
        for name, (_, _, speeds) in ex.TABLE2_PATHS.items():
            for speed in speeds:
                q = ex.joint_path(robot, name, speed)[1]
                without = errors(q, robot.execute(q))
                with_ff = errors(q, feedforward_run(q, f"{name} at {speed} mm/s"))
                table2.append(Table2Row(name, speed, q, without, with_ff, diagnose(kin, q, with_ff.encoders)))

        stage("", 7, n_stages, "Table 3: waiting for the second process", progress)
        return DemoResult(
            seed=seed,
            quick=quick,
            kinematics=kin,
            dt=robot.dt,
            model=model,
            table1=table1,
            training=training,
            feedforward=ff,
            limited=tuple(limited),
            table2=tuple(table2),
            table3=table3.result(),
        )
