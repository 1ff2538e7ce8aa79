"""``pathlearn demo``: the paper's experiments (sections 2-4) on the simulated Manutec r3.

:func:`run_demo` is a thin layer over the public API and returns a typed
:class:`~pathlearn.reports.results.DemoResult`. Table 3 needs only the identified model and the
robot's parameters, so it runs in a second process while Tables 1 and 2 run in this one; its
robots have their own seeds, so the numbers are those of a run in one process. The last stages,
beyond the paper and the true accuracy (learning from a simulated laser tracker, the paper's
outlook), run after Table 2 and change none of the paper's tables.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from ..feedforward import Feedforward
from ..identification import JointModels, identify, training_motion
from ..interfaces import Run
from ..learning import learn_path, within_limits
from ..metrics import path_errors
from ..sensing import calibration_motion, calibration_poses, static_deflection
from ..sim import LaserTracker, ManutecR3
from . import experiments as ex
from ._progress import stage
from .analysis import diagnose
from .generalization import SUITE, joints_of, robot_for
from .paper import PAPER
from .results import (
    BeyondThePaper,
    DemoResult,
    LearnedPath,
    PaperPathOurs,
    RunErrors,
    SuitePathOurs,
    Table1Result,
    Table2Row,
    TrueAccuracy,
    TrueAccuracyRow,
)
from .table3 import run_table3

#: s, the learning period: twice the 8 ms command period, as in the paper (sect. 2.1)
LEARNING_PERIOD = 0.016
#: Taps of the feedforward filter of eq. (4), the paper's 7.
N_W = 7
#: Ours (beyond the paper): the settings of ``Feedforward`` that :func:`fit_ours` fits, as
#: ``benchmarks/bench_generalization.py`` chose them on its validation paths (11 position taps
#: and 19 reversal taps; round 3 had the paper's 7 and 11).
OURS: dict[str, Any] = {"n_w": 11, "prior": "model", "n_r": 19, "direction": "held"}
#: Ours for commands learned from a sensor, which carry its noise and the alignment's errors: the
#: settings ``benchmarks/bench_static.py --validation`` chose on the validation paths in true errors
#: (the paper's 7 position taps and 11 reversal taps; :data:`OURS` fits more of that noise there).
OURS_SENSED: dict[str, Any] = {"n_w": 7, "prior": "model", "n_r": 11, "direction": "held"}
#: mm/s, speeds of Table 1's circle and of the training path (Table 2's first row).
TABLE1_SPEED, TRAINING_SPEED = 375, 500
#: The simulated laser tracker of the true-accuracy stage: 1 kHz, 15 um noise per axis, 2 ms
#: latency, its clock 0.37 s ahead of the controller's and 50 ppm fast (found again from the data).
TRACKER = {"rate": 1000.0, "latency": 0.002, "noise_std": 15e-6, "clock_offset": 0.37, "clock_drift": 50e-6}
#: Rests of the true-accuracy stage's static calibration (random poses within half of each joint's
#: half range around home, :func:`pathlearn.sensing.calibration_poses`; 0.6 s each).
CALIBRATION_POSES = 80


def identify_model(robot, seed: int) -> tuple[JointModels, Run]:
    """Stage 1: the identification experiment (a slow motion with excitation, seeded by ``seed``)
    executed on ``robot``, and the joint models identified from it at :data:`LEARNING_PERIOD`.

    Returns the models and the run (ours, beyond the paper, is fitted to it as well)."""
    run = robot.execute(training_motion(robot, period=LEARNING_PERIOD, seed=seed))
    return identify(run.command, run.measured, dt=run.dt, period=LEARNING_PERIOD), run


def learn_table1(robot, model: JointModels, iterations: int, *, progress: bool = True) -> LearnedPath:
    """Stage 2: Table 1's circle at :data:`TABLE1_SPEED` learned for ``iterations`` iterations."""
    q1 = ex.joint_path(robot, ex.TABLE1_PATH, TABLE1_SPEED)[1]
    return LearnedPath(ex.TABLE1_PATH, TABLE1_SPEED, q1, learn_path(robot, q1, model, iterations=iterations, progress=progress))


def learn_training_path(robot, model: JointModels, iterations: int, *, progress: bool = True) -> LearnedPath:
    """Stage 4: Table 2's first path at :data:`TRAINING_SPEED`, the feedforward's training path, learned."""
    q_train = ex.joint_path(robot, ex.TRAINING_PATH, TRAINING_SPEED)[1]
    return LearnedPath(ex.TRAINING_PATH, TRAINING_SPEED, q_train, learn_path(robot, q_train, model, iterations=iterations, progress=progress))


def fit_feedforward(training: LearnedPath, model: JointModels) -> Feedforward:
    """The feedforward of eq. (4) (:data:`N_W` taps) fitted to the training path's learned commands."""
    return Feedforward(n_w=N_W).fit(training.q_des, training.learned.commands, model=model)


def fit_ours(training: LearnedPath, model: JointModels, excitation: Run, kinematics=None, deflection=None) -> Feedforward:
    """Beyond the paper: ours, ``Feedforward(**OURS)`` (:data:`OURS`, or :data:`OURS_SENSED` for
    commands learned from a sensor) fitted to the same
    training path as :func:`fit_feedforward`, with ``prior_runs=excitation`` (the identification
    run) for the joints the training path does not move; as ``benchmarks/bench_generalization.py``.
    A training path learned from a sensor gives it its static term too (``static="auto"``),
    which needs the ``kinematics``; a static calibration (``deflection``) is its prior."""
    return Feedforward(**(OURS_SENSED if training.learned.sensed else OURS)).fit(
        training.q_des, training.learned, model=model, prior_runs=excitation, kinematics=kinematics, deflection=deflection
    )


def _feedforward_run(robot, ff: Feedforward, q, label: str, limited: list) -> Run:
    """``q`` executed with the feedforward's commands brought inside the limits; the notes go to ``limited``."""
    u, notes = within_limits(q, ff.apply(q), robot.limits, robot.dt)
    limited.extend(f"{label}: {note}" for note in notes)
    return robot.execute(u)


def _errors(kin, q, run, encoders=None) -> RunErrors:
    """RunErrors of ``run`` against ``q``; ``encoders`` when learn_path already has them."""
    return RunErrors(path_errors(kin, q, run.measured) if encoders is None else encoders, path_errors(kin, q, run.true))


def table1_result(robot, learning: LearnedPath, ff: Feedforward, limited: list) -> Table1Result:
    """Stage 5: Table 1 from its learning and one run of the circle with the feedforward."""
    kin, q1, learned = robot.kinematics, learning.q_des, learning.learned
    first = learned.runs[0]
    return Table1Result(
        learning=learning,
        without=_errors(kin, q1, first, learned.history[0].cartesian),
        commands=_errors(kin, q1, learned.best_run, learned.history[learned.best_iteration].cartesian),
        feedforward=_errors(kin, q1, _feedforward_run(robot, ff, q1, "Table 1", limited)),
        static_deflection_m=float(np.linalg.norm(kin.position(np.asarray(first.true)[0]) - kin.position(first.measured[0]))),
    )


def table2_rows(robot, ff: Feedforward, limited: list) -> tuple[Table2Row, ...]:
    """Stage 6: every path of Table 2 at each of its speeds, without and with the feedforward."""
    kin, rows = robot.kinematics, []
    for name, (_, _, speeds) in ex.TABLE2_PATHS.items():
        for speed in speeds:
            q = ex.joint_path(robot, name, speed)[1]
            without = _errors(kin, q, robot.execute(q))
            with_ff = _errors(kin, q, _feedforward_run(robot, ff, q, f"{name} at {speed} mm/s", limited))
            rows.append(Table2Row(name, speed, q, without, with_ff, diagnose(kin, q, with_ff.encoders)))
    return tuple(rows)


def beyond_the_paper(robot, ff: Feedforward, ours: Feedforward, table1: Table1Result, table2: tuple[Table2Row, ...], seed: int) -> BeyondThePaper:
    """Stage 7, beyond the paper: ``ours`` (:func:`fit_ours`) against ``ff``, eq. (4).

    Ours runs on ``robot``, after the paper's tables, along Table 1's circle and every path of
    Table 2 (their eq. (4) runs are the tables' own). On the test paths of the suite
    (:mod:`pathlearn.reports.generalization`) the path without a feedforward, with eq. (4) and
    with ours each run on a fresh robot of the path's seed (:func:`~.generalization.robot_for`
    with ``seed``), as in ``benchmarks/bench_generalization.py``.
    """
    kin = robot.kinematics
    limited: list[str] = []
    paper2 = {(r["path"], r["speed_mm_s"]): r["feedforward_mm"] for r in PAPER["table2"]}
    circle = table1.learning
    paths = [("Table 1", circle.name, circle.speed_mm_s, circle.q_des, table1.feedforward, PAPER["table1"]["feedforward"]["pose_mm"])]
    paths += [("Table 2", row.path, row.speed_mm_s, row.q_des, row.feedforward, paper2[(row.path, row.speed_mm_s)]) for row in table2]
    paper_paths = []
    for table, name, speed, q, in_table, paper in paths:
        run = _feedforward_run(robot, ours, q, f"ours, {table}, {name} at {speed} mm/s", limited)
        paper_paths.append(PaperPathOurs(table, name, speed, in_table.encoders, path_errors(kin, q, run.measured), paper))
    test_paths = []
    for i, case in enumerate(SUITE):
        if case.group != "test":
            continue
        q = joints_of(case, robot)
        runs = [robot_for(i, seed, case.payload).execute(q)]  # without, then eq. (4), then ours
        runs += [_feedforward_run(robot_for(i, seed, case.payload), f, q, f"{label}, {case.name}", limited) for f, label in ((ff, "eq. (4)"), (ours, "ours"))]
        without, eq4, with_ours = (path_errors(kin, q, run.measured) for run in runs)
        test_paths.append(SuitePathOurs(case.shape, case.speed_mm_s, case.payload, q, without, eq4, with_ours))
    return BeyondThePaper(ours, tuple(paper_paths), tuple(test_paths), tuple(limited))


def true_accuracy(
    robot,
    model: JointModels,
    identification: Run,
    table1: Table1Result,
    training: LearnedPath,
    table2: tuple[Table2Row, ...],
    *,
    seed: int,
    iterations: int,
    tracker: dict | None = None,
    progress=True,
) -> TrueAccuracy:
    """Stage 8, the paper's outlook: learn Table 1's circle and the training path from a laser
    tracker (``pl.sim.LaserTracker(robot.kinematics, seed=seed, **tracker)``, default
    :data:`TRACKER`), measure the gears' deflection with it at :data:`CALIBRATION_POSES` rests
    (a static calibration, :mod:`pathlearn.sensing.static`), fit ours with its static term
    (:func:`fit_ours`) to the tracker-learned training path and the calibration, remove the
    tracker and run Table 2's paths with it. Compared in true errors with the encoder-learned
    ``table1``, ``training`` and ``table2``."""
    kin, settings = robot.kinematics, dict(TRACKER if tracker is None else tracker)
    sensor = LaserTracker(kin, seed=seed, **settings)

    def learned(path: LearnedPath) -> LearnedPath:
        return LearnedPath(
            path.name, path.speed_mm_s, path.q_des, learn_path(robot, path.q_des, model, iterations=iterations, sensor=sensor, progress=progress)
        )

    circle, trained = learned(table1.learning), learned(training)
    calibration = robot.execute(calibration_motion(robot, calibration_poses(robot, CALIBRATION_POSES, seed=seed)))
    deflection = static_deflection(sensor.measure(calibration), calibration, kin)
    ff = fit_ours(trained, model, identification, kinematics=kin, deflection=deflection)
    limited: list[str] = []
    rows = []
    for row in table2:
        run = _feedforward_run(robot, ff, row.q_des, f"tracker-trained ours, {row.path} at {row.speed_mm_s} mm/s", limited)
        rows.append(TrueAccuracyRow(row.path, row.speed_mm_s, row.feedforward, _errors(kin, row.q_des, run)))
    return TrueAccuracy(
        tracker=settings,
        circle=circle,
        circle_encoders=table1.commands,
        circle_tracker=_errors(kin, circle.q_des, circle.learned.best_run),
        training=trained,
        training_true_mm=tuple(path_errors(kin, trained.q_des, run.true).pose_mean * 1e3 for run in trained.learned.runs),
        feedforward=ff,
        deflection=deflection,
        calibration_s=calibration.n_samples * calibration.dt,
        table2=tuple(rows),
        limited=tuple(limited),
    )


def run_demo(*, seed: int = 0, quick: bool = False, progress: bool = True) -> DemoResult:
    """Run the paper (Tables 1-3) on the simulated robot, and ours beyond it.

    Parameters
    ----------
    seed : int, seed of the robot's measurement noise and the identification excitation
    quick : bool, fewer learning iterations (5 instead of 20), for tests
    progress : bool, print stages and progress bars to stderr

    Table 3 runs in a spawned process, which imports the caller's main module again: a script
    that calls this needs the ``if __name__ == "__main__":`` guard. The stages are the functions
    above, in this order, on one robot (``benchmarks/bench_seeds.py`` calls them too).
    """
    iterations = 5 if quick else 20
    robot = ManutecR3(seed=seed)
    n_stages = 9
    # spawn: a fresh interpreter, whatever threads this one has; it loads the numba cache itself
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        stage("", 1, n_stages, "identifying the joint models from a slow motion with excitation", progress)
        model, identification = identify_model(robot, seed)

        stage("", 2, n_stages, f"learning the commands of Table 1's circle ({iterations} iterations)", progress)
        table1_learning = learn_table1(robot, model, iterations, progress=progress)

        # started only now, when this process has compiled (and cached) the simulator's and the
        # learning's numba functions, so that a first run does not compile them twice
        stage("", 3, n_stages, "Table 3 (contour tracking in contact, verified with the compliant sensor) starts in a second process", progress)
        table3 = pool.submit(run_table3, model, parameters=robot.parameters, seed=seed, quick=quick, progress=False)

        stage("", 4, n_stages, f"training the feedforward on Table 2's first path ({iterations} iterations)", progress)
        training = learn_training_path(robot, model, iterations, progress=progress)
        ff = fit_feedforward(training, model)
        limited: list[str] = []

        stage("", 5, n_stages, "Table 1: without learning, modified commands, feedforward", progress)
        table1 = table1_result(robot, table1_learning, ff, limited)

        stage("", 6, n_stages, "Table 2: every path without and with the feedforward", progress)
        table2 = table2_rows(robot, ff, limited)

        stage("", 7, n_stages, "beyond the paper: ours on Tables 1-2's paths and on the suite's test paths", progress)
        beyond = beyond_the_paper(robot, ff, fit_ours(training, model, identification), table1, table2, seed)

        stage("", 8, n_stages, f"true accuracy: Table 1's circle and the training path learned from a laser tracker ({iterations} iterations)", progress)
        truth = true_accuracy(robot, model, identification, table1, training, table2, seed=seed, iterations=iterations, progress=progress)

        stage("", 9, n_stages, "Table 3: waiting for the second process", progress)
        return DemoResult(
            seed=seed,
            quick=quick,
            kinematics=robot.kinematics,
            dt=robot.dt,
            model=model,
            identification=identification,
            table1=table1,
            training=training,
            feedforward=ff,
            limited=tuple(limited),
            table2=table2,
            table3=table3.result(),
            beyond_the_paper=beyond,
            true_accuracy=truth,
        )
