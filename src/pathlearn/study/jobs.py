"""What a worker does: the tasks of a study, pure functions of small dict specs.

A job (one row, :attr:`.spec.Study.jobs`) needs its robot's identified model and, for eq4 and
ours, the feedforward trained on the study's training path. Those are computed once per robot
by two tasks whose results the job tasks share:

- :func:`identify_robot` (robot, learning) -> :class:`Identified`: the identification experiment
  and eq. (1), as the demo's stage 1;
- :func:`train` (robot, learning, training, identified) -> :class:`Trained`: the training path
  learned and both feedforwards fitted to it (eq. (4) as the paper, and ours), as the demo's
  stage 4 and :func:`~pathlearn.reports.demo.fit_ours`;
- :func:`evaluate` (job, identified, trained) -> a row (a flat dict of :func:`row_columns`): the
  job's path on a fresh robot without learning, then with the job's method.

Each task builds its own robot from the spec (:func:`make_robot`), so every figure depends on
the spec alone, not on which process ran it or what ran before: a study gives the same rows on
one worker or many (the ``*wall_s`` columns aside). A task never raises: a failure becomes a
:class:`Failure` (identification, training) or the row's ``error`` (the job), and the jobs of a
failed robot record its failure.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import paths
from ..feedforward import Feedforward
from ..identification import JointModels, identify, training_motion
from ..interfaces import Run
from ..learning import learn_path
from ..metrics import path_errors
from ..reports import experiments as ex
from ..reports.demo import _feedforward_run, fit_feedforward, fit_ours
from ..reports.generalization import ACCEL
from ..reports.results import LearnedPath
from ..sim import ManutecR3
from .spec import job_key, path_name

__all__ = [
    "Failure",
    "Identified",
    "Trained",
    "evaluate",
    "failed_row",
    "identify_robot",
    "joint_path",
    "make_robot",
    "robot_key",
    "row_columns",
    "run_job",
    "train",
    "training_key",
    "warm_up",
]

#: The columns of a row that say which job it is (the axes), and their pandas dtypes.
AXES = {
    "key": "string",
    "method": "string",
    "payload_kg": "float64",
    "dt_s": "float64",
    "seed": "Int64",
    "path": "string",
    "shape": "string",
    "size_m": "float64",
    "region": "string",
    "plane": "string",
    "orientation": "string",
    "speed_m_s": "float64",
    "training": "string",
}
#: Columns after the figures: how the commands came about, how long it took, what failed.
TAIL = {
    "iterations": "Int64",
    "best_iteration": "Int64",
    "stop_reason": "string",
    "limited": "Int64",
    "n_samples": "Int64",
    "wall_s": "float64",
    "identify_wall_s": "float64",
    "train_wall_s": "float64",
    "error": "string",
}
#: Columns that measure time, not the robot: they differ between runs of the same job.
WALL_COLUMNS = ("wall_s", "identify_wall_s", "train_wall_s")


def row_columns(measure: dict) -> dict[str, str]:
    """Every column of a row for ``measure`` (``{"errors", "metrics"}``) and its pandas dtype.

    Per error source ``s`` (encoder, true) and metric ``m`` (pose, path, trailing): ``s_m_mm``,
    the mean error with the job's method (mm); ``without_s_m_mm``, without learning (mm);
    ``gain_s_m``, their ratio (without / with).
    """
    figures = {}
    for source in measure["errors"]:
        for metric in measure["metrics"]:
            figures[f"{source}_{metric}_mm"] = "float64"
            figures[f"without_{source}_{metric}_mm"] = "float64"
            figures[f"gain_{source}_{metric}"] = "float64"
    return {**AXES, **figures, **TAIL}


@dataclass(frozen=True)
class Failure:
    """A task that failed: its ``stage`` ("identification", "training") and the error's ``message``."""

    stage: str
    message: str


@dataclass(frozen=True, eq=False)
class Identified:
    """A robot's identified joint models, the identification run (ours is fitted to it too) and
    the task's wall time (s)."""

    model: JointModels
    run: Run
    wall_s: float


@dataclass(frozen=True, eq=False)
class Trained:
    """The feedforwards trained on a robot's training path (``{"eq4": ..., "ours": ...}``, a
    :class:`Failure` for one that could not be fitted), the training's learning iterations,
    best iteration and stop reason, and the task's wall time (s)."""

    feedforwards: dict[str, Feedforward | Failure]
    iterations: int
    best_iteration: int
    stop_reason: str
    wall_s: float


def _message(exc: BaseException) -> str:
    """``"LimitError: ..."``: the exception in one line."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def make_robot(robot: dict) -> ManutecR3:
    """The simulated r3 of a job's ``robot`` spec (``payload_kg``, ``dt_s``, ``seed``), fresh."""
    return ManutecR3(seed=robot["seed"], payload=robot["payload_kg"], dt=robot["dt_s"])


def build_path(path: dict, dt: float) -> paths.Path:
    """The TCP path of a path spec (:attr:`.spec.Study.paths`, or ``[training]``) sampled every ``dt`` s."""
    speed = path["speed_m_s"]
    if path["shape"] == "paper":
        p = ex.TABLE2_PATHS[ex.TRAINING_PATH][1](speed)
        return p if abs(p.dt - dt) <= 1e-12 else paths.resample(p, dt)
    c = np.asarray(path["centre_m"], dtype=float)
    size, plane, orientation = path["size_m"], path["plane"], path["orientation"]
    name = f"{path_name(path)} at {speed * 1e3:g} mm/s"
    common = {"orientation": orientation, "accel": ACCEL, "dt": dt, "name": name}
    if path["shape"] == "circle":
        return paths.circle(c, size, speed, plane=plane, **common)
    if path["shape"] == "rectangle":
        height = size * 2 / 3
        return paths.rectangle(c, size, height, speed, corner_radius=min(0.05, height / 4), plane=plane, **common)
    e1 = np.asarray(paths.PLANES[plane][0])
    return paths.line(c - size / 2 * e1, c + size / 2 * e1, speed, **common)


def joint_path(path: dict, robot) -> np.ndarray:
    """(N, 6) rad at ``robot.dt``: the joint angles of a path spec, within ``robot``'s limits."""
    orientation = "upside" if path["shape"] == "paper" else path["orientation"]
    return paths.to_joints(build_path(path, robot.dt), robot.kinematics, q0=ex.Q0[orientation], limits=robot.limits)


def identify_robot(robot: dict, learning: dict) -> Identified | Failure:
    """The identification experiment on a fresh robot (excitation seeded by the robot's seed) and
    eq. (1) identified from it at ``learning["period_s"]``, as the demo's stage 1."""
    start = time.perf_counter()
    try:
        bot = make_robot(robot)
        period = learning["period_s"]
        run = bot.execute(training_motion(bot, period=period, seed=robot["seed"]))
        model = identify(run.command, run.measured, dt=run.dt, period=period)
    except Exception as exc:  # noqa: BLE001  (recorded in every row of this robot)
        return Failure("identification", _message(exc))
    return Identified(model, run, time.perf_counter() - start)


def train(robot: dict, learning: dict, training: dict, identified: Identified | Failure) -> Trained | Failure:
    """The training path learned on a fresh robot (``learning["iterations"]``) and eq. (4) and
    ours fitted to it (:func:`~pathlearn.reports.demo.fit_feedforward`, :func:`~.fit_ours`)."""
    if isinstance(identified, Failure):
        return identified
    start = time.perf_counter()
    try:
        bot = make_robot(robot)
        q = joint_path(training, bot)
        learned = learn_path(bot, q, identified.model, iterations=learning["iterations"], progress=False)
    except Exception as exc:  # noqa: BLE001
        return Failure("training", _message(exc))
    path = LearnedPath(path_name(training), int(round(training["speed_m_s"] * 1e3)), q, learned)
    feedforwards: dict[str, Feedforward | Failure] = {}
    for method, fit in (("eq4", lambda: fit_feedforward(path, identified.model)), ("ours", lambda: fit_ours(path, identified.model, identified.run))):
        try:
            feedforwards[method] = fit()
        except Exception as exc:  # noqa: BLE001
            feedforwards[method] = Failure(f"fitting {method}", _message(exc))
    return Trained(feedforwards, len(learned.history) - 1, learned.best_iteration, learned.stop_reason, time.perf_counter() - start)


def _axes(job: dict) -> dict[str, Any]:
    path, robot = job["path"], job["robot"]
    training = job.get("training")
    return {
        "key": job_key(job),
        "method": job["method"],
        "payload_kg": robot["payload_kg"],
        "dt_s": robot["dt_s"],
        "seed": robot["seed"],
        "path": path["name"],
        "shape": path["shape"],
        "size_m": path["size_m"],
        "region": path["region"],
        "plane": path["plane"],
        "orientation": path["orientation"],
        "speed_m_s": path["speed_m_s"],
        "training": None if training is None else f"{path_name(training)} at {training['speed_m_s'] * 1e3:g} mm/s",
    }


def _figures(kin, q, without: Run, run: Run, measure: dict) -> dict[str, float]:
    out = {}
    for source in measure["errors"]:
        attr = "measured" if source == "encoder" else "true"
        before, after = path_errors(kin, q, getattr(without, attr)), path_errors(kin, q, getattr(run, attr))
        for metric in measure["metrics"]:
            w, v = getattr(before, f"{metric}_mean") * 1e3, getattr(after, f"{metric}_mean") * 1e3
            out[f"{source}_{metric}_mm"] = v
            out[f"without_{source}_{metric}_mm"] = w
            out[f"gain_{source}_{metric}"] = w / v if v > 0 else float("inf")
    return out


def evaluate(job: dict, identified: Identified | Failure, trained: Trained | Failure | None = None) -> dict[str, Any]:
    """One job's row: its path on a fresh robot without learning and with its method.

    ``eq4`` and ``ours`` run the path with the trained feedforward's commands (within the limits);
    ``learn`` learns the path's own commands for ``learning["iterations"]`` iterations (its first
    run is the one without). A failure, here or upstream, is the row's ``error``
    (``"stage: Error: message"``) with the figures left empty.
    """
    start = time.perf_counter()
    row: dict[str, Any] = dict.fromkeys(row_columns(job["measure"]))
    row.update(_axes(job))
    stage = "the path"
    try:
        if isinstance(identified, Failure):
            raise _Upstream(identified)
        row["identify_wall_s"] = identified.wall_s
        method = job["method"]
        ff: Feedforward | None = None
        if method != "learn":
            if trained is None or isinstance(trained, Failure):
                raise _Upstream(trained or Failure("training", "no training given"))
            row.update(iterations=trained.iterations, best_iteration=trained.best_iteration, stop_reason=trained.stop_reason, train_wall_s=trained.wall_s)
            fitted = trained.feedforwards[method]
            if isinstance(fitted, Failure):
                raise _Upstream(fitted)
            ff = fitted
        robot = make_robot(job["robot"])
        q = joint_path(job["path"], robot)
        row["n_samples"] = int(q.shape[0])
        if ff is None:
            stage = "learning"
            learned = learn_path(robot, q, identified.model, iterations=job["learning"]["iterations"], progress=False)
            without, run = learned.runs[0], learned.best_run
            row.update(iterations=len(learned.history) - 1, best_iteration=learned.best_iteration, stop_reason=learned.stop_reason)
            row["limited"] = len(learned.history[learned.best_iteration].limited)
        else:
            stage = "without learning"
            without = robot.execute(q)
            stage = method
            limited: list[str] = []
            run = _feedforward_run(robot, ff, q, method, limited)
            row["limited"] = len(limited)
        stage = "the errors"
        row.update(_figures(robot.kinematics, q, without, run, job["measure"]))
    except _Upstream as exc:
        row["error"] = f"{exc.failure.stage}: {exc.failure.message}"
    except Exception as exc:  # noqa: BLE001  (a job that fails is recorded, the study goes on)
        row["error"] = f"{stage}: {_message(exc)}"
    row["wall_s"] = time.perf_counter() - start
    return row


class _Upstream(Exception):
    def __init__(self, failure: Failure):
        super().__init__(failure.message)
        self.failure = failure


def run_job(job: dict) -> dict[str, Any]:
    """One job from scratch in this process: identification, training if its method needs it,
    and :func:`evaluate` (what a study shares between the jobs of a robot, done for this one)."""
    identified = identify_robot(job["robot"], job["learning"])
    trained = None if job["method"] == "learn" else train(job["robot"], job["learning"], job["training"], identified)
    return evaluate(job, identified, trained)


#: A tiny job whose tasks call every compiled kernel a study uses (simulator, identification,
#: learning, both feedforwards, the errors).
WARM_UP_JOB = {
    "robot": {"payload_kg": 15.0, "dt_s": 0.008, "seed": 0},
    "learning": {"iterations": 1, "period_s": 0.016},
    "path": {
        "name": "warm-up",
        "shape": "line",
        "size_m": 0.05,
        "region": "centre",
        "centre_m": [0.8, 0.0, 0.8],
        "plane": "horizontal",
        "orientation": "downside",
        "speed_m_s": 0.2,
    },
    "method": "ours",
    "measure": {"errors": ["encoder", "true"], "metrics": ["pose"]},
}


_warm = False


def warm_up() -> float:
    """Compile, or load from numba's cache, every kernel a job uses, in this process (a worker's
    first job then measures the work, not the compiler), once; returns the seconds it took."""
    global _warm
    start = time.perf_counter()
    if not _warm:
        run_job(dict(WARM_UP_JOB, training=WARM_UP_JOB["path"]))
        _warm = True
    return time.perf_counter() - start


def failed_row(job: dict, message: str) -> dict[str, Any]:
    """The row of a job that could not run at all (its worker died, the cluster failed): its
    axes and ``message`` as the ``error``."""
    row: dict[str, Any] = dict.fromkeys(row_columns(job["measure"]))
    row.update(_axes(job), error=message)
    return row


def robot_key(job: dict) -> str:
    """The identity of a job's identification task (its robot and learning period)."""
    return job_key({"identify": job["robot"], "period_s": job["learning"]["period_s"]})


def training_key(job: dict) -> str:
    """The identity of a job's training task (its robot, learning and training path)."""
    return job_key({"train": job["robot"], "learning": job["learning"], "training": job["training"]})
