"""Section 4 of the paper on the simulated Manutec r3: contour tracking in contact (Table 3,
Figure 7) with the force-extended feedforward of eq. (5).

:func:`run_table3` takes the joint models the demo identified in free motion and

1. builds the contact robot (:mod:`pathlearn.reports.contact_setup` describes it and its noise);
2. learns the commands (``learn_path``) of two *training* paths in contact: one turn along the
   contour at :data:`~.contact_setup.TRAINING_SPEEDS` with the preload varied smoothly by up to
   :data:`~.contact_setup.PRELOAD_VARIATION` (between 3 and 9 mm, 3.3 to 10 N), so that the
   contact force changes on its own and excites the force taps; no test path is a training path;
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

import numpy as np

from .. import metrics, paths
from ..contact import CompliantSensor, Contour, ContourContact, evaluate_tracking, predicted_joint_forces, tracking_path
from ..feedforward import Feedforward
from ..identification import JointModels
from ..learning import learn_path, within_limits
from ..sim import ManutecR3
from ..sim.parameters import ManutecR3Parameters
from . import contact_setup as cs
from ._progress import stage
from .results import ContactNoise, ForceTerms, LearnedPath, Table3Result, Table3Row

__all__ = ["run_table3"]


def run_table3(
    model: JointModels,
    *,
    parameters: ManutecR3Parameters | None = None,
    seed: int = 0,
    quick: bool = False,
    progress: bool = True,
    encoder_noise: float = cs.ENCODER_NOISE,
    force_noise: float = cs.FORCE_NOISE,
    torque_noise: float = cs.TORQUE_NOISE,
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
    if not isinstance(model, JointModels):
        raise TypeError(f"model: expected JointModels (see pathlearn.identify), got {type(model).__name__}")
    iterations = 5 if quick else 20
    parameters = ManutecR3Parameters() if parameters is None else parameters
    free = ManutecR3(parameters)
    kin, home = free.kinematics, free.home
    sensor = CompliantSensor(force_noise=force_noise, torque_noise=torque_noise)
    contact = ContourContact(Contour.irregular(kin.position(home), radius=cs.CONTOUR_RADIUS, seed=cs.CONTOUR_SEED), sensor)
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

    n_stages = 3
    speeds_text = ", ".join(map(str, cs.TRAINING_SPEEDS))
    stage("table 3: ", 1, n_stages, f"learning the training paths in contact at {speeds_text} mm/s ({iterations} iterations)", progress)
    training = []
    for speed in cs.TRAINING_SPEEDS:
        q = joints(cs.training_path(contact, speed * 1e-3))
        name = f"contour, preload {contact.preload * 1e3:g} ± {cs.PRELOAD_VARIATION * 1e3:g} mm"
        training.append(LearnedPath(name, speed, q, learn_path(robot, q, model, iterations=iterations, progress=progress)))
    ws = [t.q_des for t in training]
    us = [t.learned.commands for t in training]
    ff = Feedforward(n_w=cs.N_W, n_f=cs.N_F).fit(ws, us, model=model, forces=[forces(q) for q in ws])
    ff4 = Feedforward(n_w=cs.N_W).fit(ws, us, model=model)

    speeds = sorted({v for _, v, _ in cs.TESTS} | set(cs.FORCE_TERM_SPEEDS))
    q_des = {v: joints(tracking_path(contact, v * 1e-3)) for v in speeds}
    f_hat = {v: forces(q) for v, q in q_des.items()}
    limited = []

    def commands(filt, v, label):
        q = q_des[v]
        u, notes = within_limits(q, filt.apply(q, f_hat[v]) if filt.r_f_.shape[1] else filt.apply(q), robot.limits, dt)
        limited.extend(f"{label} at {v} mm/s: {note}" for note in notes)
        return u

    stage("table 3: ", 2, n_stages, "Table 3: tests 1-5 with the eq. (5) feedforward, 6-7 with the original controller", progress)
    runs = [robot.execute(commands(ff, v, f"test {test}") if controller == "feedforward" else q_des[v]) for test, v, controller in cs.TESTS]
    evaluation = evaluate_tracking(runs, kin, contact)
    rows = tuple(Table3Row(test, v, controller, errors, run) for (test, v, controller), errors, run in zip(cs.TESTS, evaluation.tests, runs))

    stage("table 3: ", 3, n_stages, "the force terms: eq. (5) against eq. (4) trained on the same data", progress)
    paired = {}
    for key, filt in (("with force terms", ff), ("without force terms", ff4)):
        paired_robot = contact_robot()  # same seed: the same noise in the same order for both filters
        paired[key] = [paired_robot.execute(commands(filt, v, key)) for v in cs.FORCE_TERM_SPEEDS]

    def tests(key):
        return tuple(evaluate_tracking([run], kin, contact).tests[0] for run in paired[key])

    def pose_m(key):
        return tuple(metrics.path_errors(kin, q_des[v], run.measured).pose_mean for v, run in zip(cs.FORCE_TERM_SPEEDS, paired[key]))

    # the force terms' own share of the commands, sum_i r_fi (f_hat(k + n_t + i) - f(k)), per joint
    share = np.max([np.abs(ff.apply(q_des[v], f_hat[v]) - ff.apply(q_des[v], np.zeros_like(f_hat[v]))).max(axis=0) for v in cs.FORCE_TERM_SPEEDS], axis=0)
    force_terms = ForceTerms(
        speeds_mm_s=cs.FORCE_TERM_SPEEDS,
        with_terms=tests("with force terms"),
        without_terms=tests("without force terms"),
        with_pose_m=pose_m("with force terms"),
        without_pose_m=pose_m("without force terms"),
        largest_force_correction_rad=share,
        repeatability_mm=abs(rows[0].errors.measured_mm - rows[1].errors.measured_mm),
    )
    return Table3Result(
        rows=rows,
        evaluation=evaluation,
        force_terms=force_terms,
        training=tuple(training),
        feedforward=ff,
        feedforward_positions_only=ff4,
        contact=contact,
        noise=ContactNoise(encoder_noise, force_noise, torque_noise),
        q_des=q_des,
        limited=tuple(limited),
        iterations=iterations,
    )
