"""Section 4 of the paper on the simulated Manutec r3: contour tracking in contact (Table 3,
Figure 7) with the force-extended feedforward of eq. (5).

:func:`run_table3` takes the joint models the demo identified in free motion and

1. builds the contact robot: the same robot parameters, the gripper pressing with the compliant
   wrist sensor against an irregular disc (:meth:`pathlearn.contact.Contour.irregular`, radius
   125 mm, its axis through the TCP at ``robot.home``, 6 mm planned preload), with small noise
   so that a repeated test is not a copy: encoder noise of :data:`ENCODER_NOISE` counts (link
   side, added before the reported angle is quantized) and white sensor noise of
   :data:`FORCE_NOISE` N and :data:`TORQUE_NOISE` N m per component (a strain-gauge wrist sensor's
   resolution; up to 20 um and 10 um of sensed deviation per sample before the evaluation's 10 Hz
   low-pass). Both corrupt what is recorded, not the motion: the simulator's servo reads its
   own noise-free encoder and has no repeatability error, so two runs of the same commands
   move identically and differ only in what the encoders and the sensor report;
2. learns the commands (``learn_path``) of two *training* paths in contact: one turn along the
   contour at :data:`TRAINING_SPEEDS` with the preload varied smoothly by up to
   :data:`PRELOAD_VARIATION` (between 3 and 9 mm, 3.3 to 10 N), so that the contact force changes
   on its own and excites the force taps; no test path is a training path;
3. trains ``Feedforward(n_w=7, n_f=7)`` (eq. 5) on them with the predicted joint forces
   (:func:`pathlearn.contact.predicted_joint_forces` on the nominal contour, which is all a planner
   knows), and ``Feedforward(n_w=7)`` (eq. 4) on the same data for comparison;
4. runs the paper's seven tests along the tracking path (:func:`pathlearn.contact.tracking_path`):
   tests 1-5 with the eq. (5) feedforward at 31, 31, 125, 250 and 375 mm/s (its commands kept
   inside the limits with :func:`pathlearn.learning.within_limits`), tests 6-7 with the original
   controller (commands = desired joints) at 31 and 125 mm/s, and evaluates them with
   :func:`pathlearn.contact.evaluate_tracking` (test 1 is the reference);
5. compares eq. (5) with eq. (4) at 31, 125, 250 and 375 mm/s, paired: two fresh robots with the
   same seed draw the same noise, so the difference is that of the commands alone.

Measured and true errors are those of :func:`pathlearn.contact.evaluate_tracking` (mean absolute
radial error along the contour, mm); ``true_mm`` includes the gear springs' static sag under
gravity, which the encoders cannot see and which the sensed totals (relative to test 1) exclude.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .. import metrics, paths
from ..contact import CompliantSensor, Contour, ContourContact, TrackingEvaluation, evaluate_tracking, predicted_joint_forces, tracking_path
from ..feedforward import Feedforward
from ..identification import JointModels
from ..learning import learn_path, within_limits
from ..sim import ManutecR3
from ..sim.parameters import ManutecR3Parameters
from ._progress import stage
from .paper import PAPER

__all__ = [
    "ENCODER_NOISE",
    "FORCE_NOISE",
    "TORQUE_NOISE",
    "PRELOAD_VARIATION",
    "TRAINING_SPEEDS",
    "TESTS",
    "FIGURE7_TESTS",
    "Table3Result",
    "run_table3",
    "training_path",
]

#: Standard deviation of the encoder noise, in encoder counts (link side: ``ENCODER_NOISE * resolution``).
ENCODER_NOISE = 0.3
#: N and N m, standard deviation of the sensor's white noise on each force and torque component.
FORCE_NOISE, TORQUE_NOISE = 0.05, 0.005
#: m, largest change of the training paths' preload from the planned 6 mm.
PRELOAD_VARIATION = 0.003
#: mm/s, speeds of the training paths.
TRAINING_SPEEDS = (150, 300)
#: Table 3: (test, speed mm/s, controller).
TESTS = (
    (1, 31, "feedforward"),
    (2, 31, "feedforward"),
    (3, 125, "feedforward"),
    (4, 250, "feedforward"),
    (5, 375, "feedforward"),
    (6, 31, "original"),
    (7, 125, "original"),
)
#: Tests drawn in Figure 7 (31, 125 and 375 mm/s with the feedforward).
FIGURE7_TESTS = (1, 3, 5)
#: Speeds (mm/s) of the comparison with and without the force terms.
FORCE_TERM_SPEEDS = (31, 125, 250, 375)
#: Taps of the feedforward filter: position (the paper's 7) and force.
N_W, N_F = 7, 7
#: Seed of the contour's irregularities: one contour for every run and every seed.
CONTOUR_SEED = 0


@dataclass
class Table3Result:
    """Everything :func:`run_table3` measured.

    Attributes
    ----------
    results : dict, JSON-ready: ``table3`` (seven rows ``test, speed_mm_s, controller,
        measured_mm, contour_difference_mm, sensed_total_mm, true_mm``), ``force_terms``,
        ``figure7`` (summary), ``setup``, ``paper``, ``runtime_s``
    evaluation : TrackingEvaluation of the seven tests (test 1 the reference)
    runs : tuple of the seven Runs
    q_des : dict, speed mm/s -> (N, 6) rad, the tracking paths
    feedforward : Feedforward, eq. (5) (``n_f = 7``), used in tests 1-5
    feedforward_positions_only : Feedforward, eq. (4), trained on the same data
    training : list of (q_des (N, 6) rad, LearnResult), the training paths in contact
    contact : ContourContact, the set-up (with its sensor noise)
    kinematics : Kinematics of the robot
    """

    results: dict
    evaluation: TrackingEvaluation
    runs: tuple
    q_des: dict
    feedforward: Feedforward
    feedforward_positions_only: Feedforward
    training: list
    contact: ContourContact
    kinematics: object

    @property
    def figure7_angle(self) -> np.ndarray:
        """(M,) rad, contour angles of :attr:`figure7_mm` (from world x towards world y)."""
        return self.evaluation.angle

    @property
    def figure7_speeds(self) -> tuple[int, ...]:
        """mm/s of the rows of :attr:`figure7_mm`."""
        return tuple(TESTS[t - 1][1] for t in FIGURE7_TESTS)

    @property
    def figure7_mm(self) -> np.ndarray:
        """(3, M) mm, ``|sensed - measured radial position|`` along the contour for the tests
        :data:`FIGURE7_TESTS` (31, 125 and 375 mm/s): Figure 7 of the paper."""
        return self.evaluation.figure7_mm[[t - 1 for t in FIGURE7_TESTS]]


def training_path(contact: ContourContact, speed: float, *, variation: float = PRELOAD_VARIATION) -> paths.Path:
    """One turn along the contour at ``speed`` m/s with a smoothly varying preload.

    :func:`pathlearn.contact.tracking_path` with the TCP moved radially so that the preload is
    ``contact.preload + variation * m(s)`` with ``m(s)`` proportional to
    ``sin²(pi s) (sin 6 pi s + 0.5 sin(14 pi s + 1))`` along the fraction ``s`` of the path's
    length, scaled to ``max |m| = 1``: three and seven periods per turn, fading in and out so that
    the path starts and ends like the tracking path.
    """
    base = tracking_path(contact, speed)
    p = np.array(base.position)
    contour = contact.contour
    theta = contour.angle(p)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    s /= s[-1]
    m = np.sin(np.pi * s) ** 2 * (np.sin(6 * np.pi * s) + 0.5 * np.sin(14 * np.pi * s + 1.0))
    m /= np.abs(m).max()
    radial = np.column_stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)])
    p -= (contour.sign * variation * m)[:, None] * radial  # more preload: further into the contour
    return paths.sampled(p, dt=base.dt, orientation=base.rotation[0], name=f"contour, varying preload, at {speed * 1e3:.0f} mm/s")


def run_table3(
    model: JointModels,
    *,
    parameters: ManutecR3Parameters | None = None,
    seed: int = 0,
    quick: bool = False,
    progress: bool = True,
    encoder_noise: float = ENCODER_NOISE,
    force_noise: float = FORCE_NOISE,
    torque_noise: float = TORQUE_NOISE,
) -> Table3Result:
    """Section 4 of the paper on the simulated robot (see the module docstring for the set-up).

    Parameters
    ----------
    model : JointModels
        Identified on the free-motion robot (the demo's, 16 ms).
    parameters : ManutecR3Parameters, optional
        Of the free-motion robot (default ``ManutecR3Parameters()``); the contact robot uses
        them with its own seed and noise.
    seed : int, seed of the contact robot's encoder and sensor noise
    quick : bool, fewer learning iterations (5 instead of 20), for tests
    progress : bool, print stages and progress bars to stderr
    encoder_noise : float, counts, standard deviation of the encoder noise
    force_noise, torque_noise : float N, N m, standard deviation of the sensor noise

    Returns
    -------
    Table3Result
    """
    start = time.perf_counter()
    if not isinstance(model, JointModels):
        raise TypeError(f"model: expected JointModels (see pathlearn.identify), got {type(model).__name__}")
    iterations = 5 if quick else 20
    parameters = ManutecR3Parameters() if parameters is None else parameters
    free = ManutecR3(parameters)
    kin, home = free.kinematics, free.home
    sensor = CompliantSensor(force_noise=force_noise, torque_noise=torque_noise)
    contact = ContourContact(Contour.irregular(kin.position(home), radius=0.125, seed=CONTOUR_SEED), sensor)
    nominal = contact.nominal()
    noise = encoder_noise * np.asarray(free.resolution)

    def contact_robot():
        return ManutecR3(parameters, seed=seed, noise=noise, contact=contact)

    robot = contact_robot()
    dt = robot.dt

    def joints(path):
        return paths.to_joints(path, kin, q0=home, limits=robot.limits)

    def forces(q):
        return predicted_joint_forces(q, kin, nominal, dt=dt)

    n_stages = 4
    stage("table 3: ", 1, n_stages, f"learning the training paths in contact at {', '.join(map(str, TRAINING_SPEEDS))} mm/s ({iterations} iterations)", progress)
    training = []
    for speed in TRAINING_SPEEDS:
        q = joints(training_path(contact, speed * 1e-3))
        training.append((q, learn_path(robot, q, model, iterations=iterations, progress=progress)))
    ws = [q for q, _ in training]
    us = [learned.commands for _, learned in training]
    ff = Feedforward(n_w=N_W, n_f=N_F).fit(ws, us, model=model, forces=[forces(q) for q in ws])
    ff4 = Feedforward(n_w=N_W).fit(ws, us, model=model)

    speeds = sorted({v for _, v, _ in TESTS} | set(FORCE_TERM_SPEEDS))
    q_des = {v: joints(tracking_path(contact, v * 1e-3)) for v in speeds}
    f_hat = {v: forces(q) for v, q in q_des.items()}
    limited = []

    def commands(filt, v, label):
        q = q_des[v]
        u, notes = within_limits(q, filt.apply(q, f_hat[v]) if filt.r_f_.shape[1] else filt.apply(q), robot.limits, dt)
        limited.extend(f"{label} at {v} mm/s: {note}" for note in notes)
        return u

    stage("table 3: ", 2, n_stages, "Table 3: tests 1-5 with the eq. (5) feedforward, 6-7 with the original controller", progress)
    runs = []
    for test, v, controller in TESTS:
        u = commands(ff, v, f"test {test}") if controller == "feedforward" else q_des[v]
        runs.append(robot.execute(u))
    evaluation = evaluate_tracking(runs, kin, contact)
    table3 = [{"test": test, "speed_mm_s": v, "controller": controller} for test, v, controller in TESTS]
    for row, values in zip(table3, evaluation.table()):
        row.update({key: values[key] for key in ("measured_mm", "contour_difference_mm", "sensed_total_mm", "true_mm")})

    stage("table 3: ", 3, n_stages, "the force terms: eq. (5) against eq. (4) trained on the same data", progress)
    force_terms = _compare_force_terms(ff, ff4, contact_robot, commands, q_des, f_hat, kin, contact)
    force_terms["repeatability_mm"] = abs(table3[0]["measured_mm"] - table3[1]["measured_mm"])

    stage("table 3: ", 4, n_stages, "collecting the results", progress)
    fig7 = evaluation.figure7_mm[[t - 1 for t in FIGURE7_TESTS]]
    results = {
        "table3": table3,
        "force_terms": force_terms,
        "figure7": {
            "tests": list(FIGURE7_TESTS),
            "speeds_mm_s": [TESTS[t - 1][1] for t in FIGURE7_TESTS],
            "mean_mm": fig7.mean(axis=1).tolist(),
            "min_mm": fig7.min(axis=1).tolist(),
            "max_mm": fig7.max(axis=1).tolist(),
        },
        "setup": {
            "contour": {"centre_m": contact.contour.centre.tolist(), "radius_m": contact.contour.radius, "irregularity_seed": CONTOUR_SEED,
                        "preload_m": contact.preload, "path_radius_m": contact.path_radius, "friction": contact.friction},
            "noise": {"encoder_counts": encoder_noise, "force_N": force_noise, "torque_N_m": torque_noise},
            "training": {
                "paths": [f"contour, preload {contact.preload * 1e3:g} ± {PRELOAD_VARIATION * 1e3:g} mm, at {v} mm/s" for v in TRAINING_SPEEDS],
                "iterations": iterations,
                "pose_mm": [[it.cartesian.pose_mean * 1e3 for it in learned.history] for _, learned in training],
                "best_iteration": [int(learned.best_iteration) for _, learned in training],
            },
            "feedforward": {"n_w": N_W, "n_f": N_F, "force_prior_std_rad_per_N_m": ff.force_prior_std, "r_f_urad_per_N_m": (ff.r_f_ * 1e6).tolist()},
            "limited": limited,
        },
        "paper": PAPER["table3"],
        "seed": seed,
        "quick": quick,
        "runtime_s": time.perf_counter() - start,
    }
    return Table3Result(
        results=results,
        evaluation=evaluation,
        runs=tuple(runs),
        q_des=q_des,
        feedforward=ff,
        feedforward_positions_only=ff4,
        training=training,
        contact=contact,
        kinematics=kin,
    )


def _compare_force_terms(ff, ff4, contact_robot, commands, q_des, f_hat, kin, contact) -> dict:
    """Mean radial errors along the contour with eq. (5) and eq. (4), paired runs (same noise)."""
    out = {"speeds_mm_s": list(FORCE_TERM_SPEEDS)}
    for key, filt in (("with_force_terms", ff), ("without_force_terms", ff4)):
        robot = contact_robot()  # same seed: the same noise in the same order for both filters
        runs = [robot.execute(commands(filt, v, key.replace("_", " "))) for v in FORCE_TERM_SPEEDS]
        tests = [evaluate_tracking([run], kin, contact).tests[0] for run in runs]
        out[f"{key}_mm"] = [t.measured_mm for t in tests]
        out[f"{key}_true_mm"] = [t.true_mm for t in tests]
        out[f"{key}_pose_mm"] = [metrics.path_errors(kin, q_des[v], run.measured).pose_mean * 1e3 for v, run in zip(FORCE_TERM_SPEEDS, runs)]
    with_, without = np.array(out["with_force_terms_mm"]), np.array(out["without_force_terms_mm"])
    out["mean_with_mm"] = float(with_.mean())
    out["mean_without_mm"] = float(without.mean())
    out["relative_change"] = float(with_.mean() / without.mean() - 1.0)
    # the force terms' own share of the commands, sum_i r_fi (f_hat(k + n_t + i) - f(k)), per joint
    share = np.max([np.abs(ff.apply(q_des[v], f_hat[v]) - ff.apply(q_des[v], np.zeros_like(f_hat[v]))).max(axis=0) for v in FORCE_TERM_SPEEDS], axis=0)
    out["largest_force_correction_urad"] = (share * 1e6).tolist()
    return out

