"""Level 2 of the paper (sect. 2.2): learn the commands that make the robot follow one path."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from tqdm.auto import tqdm

from .._validation import as_count, as_positive, as_signal, as_stride, as_vector, check_period
from ..errors import ExcitationError, PeriodError, ShapeError
from ..estimation import LS_FLOOR
from ..identification import JointModels, refine
from ..interfaces import PositionControlledRobot, Run, TcpMeasurement, TcpSensor
from ..metrics import PathErrors, path_errors
from ..sensing import align
from .inverse_kalman import choose_prior
from .limits import Corrector
from .result import Iteration, LearnResult, Update
from .sensed import ARM_JOINTS, sensed_errors

__all__ = ["learn_path"]

#: Relative drop of the criterion that counts as progress for ``patience``.
_PROGRESS = 0.01
#: Line-search factors below this stop learning (the model no longer points downhill).
_MIN_STEP = 2.0**-8
#: A joint is above its noise level when its rms error exceeds this many times the rms of what
#: its encoders add (quantization and noise).
_ABOVE_NOISE = 3.0
#: Share of a joint's error the model must explain (``1 - σ²/mean(e²)``, σ the noise level of
#: maximum evidence); below it the model cannot make the correction the error needs.
_MIN_EXPLAINED = 0.5
#: Share of the limits a retimed path may use (:attr:`LearnResult.speed_scale`): room for the
#: learning's last corrections.
_SCALE_MARGIN = 0.95
#: Nats of log evidence by which a model refined from the runs must explain a joint's error
#: better than the current model to replace it (20:1 odds).
_EVIDENCE_MARGIN = 3.0


def _corrections(error: np.ndarray, model: JointModels, stride: int, starts: list) -> list:
    """Maximum-evidence correction of every joint from errors (N, n_joints) at the command period,
    each search started from the previous choice of that joint. The joints are independent and
    their solver releases the GIL: they run on all cores, with the same results as one by one."""
    with ThreadPoolExecutor(max_workers=min(model.n_joints, os.cpu_count() or 1)) as pool:
        jobs = [pool.submit(choose_prior, error[::stride, j], model.g[j], model.n_t[j], start=starts[j]) for j in range(model.n_joints)]
        return [job.result() for job in jobs]


def _checked_run(robot, run, commands: np.ndarray) -> Run:
    """``run`` if it is a :class:`Run` of ``commands`` at ``robot.dt``, else a clear error naming the robot."""
    who = f"robot {type(robot).__name__}"
    if not isinstance(run, Run):
        raise TypeError(f"{who}: execute() returned {type(run).__name__}, expected a pathlearn.Run")
    if abs(run.dt - robot.dt) > 1e-9 * robot.dt:
        raise PeriodError(f"{who}: execute() returned a run sampled every {run.dt:g} s, but robot.dt is {robot.dt:g} s")
    if run.measured.shape != commands.shape:
        raise ShapeError(f"{who}: execute() returned measured of shape {run.measured.shape} for commands of shape {commands.shape}")
    return run


def _with_joint(model: JointModels, other: JointModels, j: int) -> JointModels:
    """``model`` with joint ``j``'s dead time, taps, noise level and selection taken from ``other``."""

    def take(mine, theirs):
        return tuple(theirs[k] if k == j else mine[k] for k in range(len(mine)))

    noise = np.array(model.noise_std)
    noise[j] = other.noise_std[j]
    return JointModels(
        dt=model.dt,
        command_dt=model.command_dt,
        n_t=take(model.n_t, other.n_t),
        g=take(model.g, other.g),
        g0=model.g0,
        noise_std=noise,
        selection=take(model.selection, other.selection) if model.selection and other.selection else model.selection,
        joint_names=model.joint_names,
    )


def _explained(choice, e: np.ndarray) -> float:
    """Share of the errors ``e`` (model period) that the correction of ``choice`` explains."""
    power = float(np.mean(e**2))
    return 1.0 - choice.noise_std**2 / power if power > 0 else 1.0


def _needed_scale(want: np.ndarray, limits, dt: float, joints: list[int], from_rest: bool) -> dict[int, tuple[float, str, float]]:
    """For each of ``joints``: (speed scale at which ``want`` fits the limits, the limit that
    decides, how many times that limit ``want`` needs). Speeds scale with the path's speed scale
    ``s``, accelerations with ``s²`` (a correction's higher derivatives faster still), so
    ``s = margin · min(1 / speed ratio, 1 / sqrt(acceleration ratio))``."""
    u = np.vstack([want[:1], want]) if from_rest else np.asarray(want)
    out: dict[int, tuple[float, str, float]] = {}
    for order, rate, _ in limits.rates(u, dt):
        limit = limits.speed if order == 1 else limits.acceleration
        ratio = np.max(np.abs(rate), axis=0) / limit
        for j in joints:
            scale = min(1.0, _SCALE_MARGIN * float(ratio[j]) ** (-1.0 / order))
            if j not in out or scale < out[j][0]:
                out[j] = (scale, "speed" if order == 1 else "acceleration", float(ratio[j]))
    return out


def _to_command_grid(du: np.ndarray, n_samples: int, stride: int) -> np.ndarray:
    """Corrections at the model period (knots every ``stride`` commands) interpolated linearly to
    all commands; beyond the last knot (seen by no measurement) the last correction is held."""
    return np.interp(np.arange(n_samples), np.arange(du.size) * stride, du)


def learn_path(
    robot,
    q_des,
    model: JointModels,
    iterations: int = 20,
    *,
    kinematics=None,
    max_deviation=0.2,
    patience: int | None = 5,
    q_cutoff: float | None = None,
    sensor: TcpSensor | None = None,
    sensed_joints=None,
    sensor_bandwidth: float | None = 5.0,
    progress: bool = True,
) -> LearnResult:
    """Learn the commands that make ``robot`` follow ``q_des`` (eqs. 2-3), iteratively.

    The desired path is executed as the first commands. Then, repeatedly, the errors
    ``e = q_des - measured`` of the best run so far give a command change ``Δu`` per joint (the
    inverse Kalman filter of :mod:`.inverse_kalman`), ``best + step · Δu`` is executed, and the
    run becomes the new best if its criterion ``sum_j mean(e_j²) / noise_std_j²`` is lower.
    Robustness against model error:

    - the prior of ``Δu`` (size and a curvature prior that acts as a zero-phase low-pass) and the
      noise level are chosen each time by maximum evidence, so errors that look like noise are
      not inverted and high frequencies are only corrected when the data support it;
    - a per-joint step: doubled (up to 1) when a joint's error fell, halved when it rose, and
      every trial starts from the best commands, so a wrong direction is a line search rather
      than a divergence; the result is never worse than the best run;
    - optionally an explicit zero-phase Butterworth Q-filter (``q_cutoff``) on the total
      correction;
    - a joint that stalls above its noise level (rms error above 3x what its encoders add,
      ``robot.resolution / √12`` and ``robot.noise_std`` if it has one) is looked at: its error
      did not fall in a trial, or the model explains less than half of it. The prior is
      searched afresh and the joint's model is refined from every run so far
      (:func:`pathlearn.identification.refine`: every learning run is identification data; the
      dead time and a longer impulse response chosen again); whichever explains the best run's
      error better by 3 nats of evidence replaces the joint's model and its step restarts at 1,
      else the step keeps halving. What was seen (also whether the speed/acceleration limits
      reduced its last correction: a poor model's inverse can ask for more acceleration than the
      path needs) and done is in ``Iteration.actions``.

    Every trial is checked with ``robot.limits.check`` before it is sent: corrections beyond
    ``max_deviation`` and positions beyond the limits are clamped, and where the speed or
    acceleration limits would be exceeded the step is halved locally (tapering back to the full
    step within a few samples) until they hold, a joint without any room keeping its best
    commands; each such action is reported in ``Iteration.limited``. When these limits hold a
    joint above its noise level at the end, the stop reason says so in plain words and
    ``LearnResult.speed_scale`` (< 1) is the speed at which the commands the learning would send
    next fit (speeds scale with it, accelerations with its square; 95 % of the limits): run the
    path that much slower (:func:`pathlearn.paths.retime`) and learn it again. Commands that no
    measurement in the run can see (the last ``n_t + 1`` model samples) hold the last estimated
    correction. A model identified at a multiple of ``robot.dt`` learns on its own grid; its
    corrections are interpolated linearly to the command period.

    Parameters
    ----------
    robot : PositionControlledRobot
    q_des : (n_samples, n_joints) rad
        Desired joint positions at ``robot.dt``, inside the limits (e.g. from
        :func:`pathlearn.paths.to_joints`, whose carried period must be ``robot.dt``); the run
        starts at rest at ``q_des[0]``.
    model : JointModels
        Identified at ``robot.dt`` or a multiple of it.
    iterations : int
        Largest number of executions after the first.
    kinematics : Kinematics (anything with ``position(q) -> (n, 3)`` m), optional
        For Cartesian errors in the history; default ``robot.kinematics`` if present.
    max_deviation : float or (n_joints,) rad
        Largest allowed ``|commands - q_des|``.
    patience : int or None
        Stop when the criterion has not dropped by 1 % over this many iterations, or when the
        step has shrunk below 2⁻⁸ on every joint; None: always run ``iterations``.
    q_cutoff : float, Hz, optional
        Cut-off of the optional Q-filter.
    sensor : TcpSensor, optional
        An external measurement of the TCP (``sensor.measure(run) -> TcpMeasurement`` after each
        run, e.g. :class:`pathlearn.sim.LaserTracker`, or a tracker's logs): the learning then
        brings the *sensed* error down, gear deflection included, instead of the encoders'.
        Each measurement is aligned to the run's clock and rows (:func:`pathlearn.sensing.align`:
        clock offset and drift estimated from the motion, the samples around each row averaged,
        rows in a dropout filled); the difference between the sensed TCP and the one the
        encoders predict is mapped onto ``sensed_joints`` by damped least squares through the
        Jacobian (:mod:`pathlearn.learning.sensed`). ``Iteration.joint_mean`` and
        ``Iteration.cartesian`` then use these sensed errors. Acceptance compares what the sensor
        saw of the TCP: ``n_s mean(d²) / s²``, the sensed TCP's distances ``d`` from the path (m)
        over the sensor's noise per row ``s`` (m), counted once for each of the ``n_s`` joints it
        is mapped onto, plus ``sum_j mean(e_j²) / noise_std_j²`` of the joints it does not see (the
        wrist's encoder errors). (Round 1 compared the mapped joint errors; their noise weights
        put the base joint's and the wrist's before the TCP: on ``benchmarks/bench_true_accuracy.py``
        Table 1's circle ended at 0.047 mm true on average and 0.087 mm at worst over seeds 0-4,
        against 0.034 and 0.042 mm with this criterion.) ``Iteration.encoder_cartesian``
        keeps the encoders' view, ``Iteration.alignment`` the alignment and
        ``LearnResult.measurements`` every measurement. Needs ``kinematics``.
    sensed_joints : sequence of int, optional
        The joints the sensed error is mapped onto. Default: the arm, joints 0-2, for a
        position-only sensor (the wrist keeps its encoder errors); all joints when the sensor
        measures the orientation too.
    sensor_bandwidth : float, Hz, or None
        What the encoders miss is learned below this frequency (a zero-phase low-pass, which
        also keeps the sensor's noise out): above it the encoders' models do not predict the
        links (elastic gears ringing). None: as sensed. See :mod:`pathlearn.learning.sensed`.
    progress : bool
        Show a progress bar.

    Returns
    -------
    LearnResult

    Raises
    ------
    LimitError
        ``q_des`` itself outside the robot's limits.
    PeriodError
        ``q_des`` carrying another period than ``robot.dt``, or a robot returning runs at
        another period.
    ShapeError, NonFiniteError, ValueError, TypeError
        Bad arguments, each naming the argument; a robot whose ``execute`` returns something
        other than a :class:`~pathlearn.Run` of the commands' shape.

    Anything raised after the first run (a :class:`~pathlearn.robots.ControllerError`, Ctrl-C)
    carries what was learned until then as ``exc.learned``, a :class:`LearnResult` (its best
    commands are those of the best run so far).
    """
    if not isinstance(robot, PositionControlledRobot):
        raise TypeError(f"robot: expected a PositionControlledRobot (n_joints, dt, limits, resolution, execute), got {type(robot).__name__}")
    if not isinstance(model, JointModels):
        raise TypeError(f"model: expected JointModels (see pathlearn.identify), got {type(model).__name__}")
    n = robot.n_joints
    if model.n_joints != n:
        raise ShapeError(f"model: expected a model of {n} joints like the robot, got {model.n_joints}")
    if abs(model.command_dt - robot.dt) > 1e-9 * robot.dt:
        raise ValueError(f"model: identified from commands every {model.command_dt} s, but robot.dt is {robot.dt} s")
    stride = as_stride("model.dt", model.dt, robot.dt)
    minimum = (max(model.n_t) + 1) * stride + 1
    check_period("q_des", q_des, robot.dt, owner="robot.dt")
    from_rest = bool(getattr(robot, "starts_from_rest", False))  # a real controller: commands[1] is reached from rest
    q_des = robot.limits.check(as_signal("q_des", q_des, n_joints=n, min_samples=minimum), robot.dt, name="q_des", from_rest=from_rest)
    iterations = as_count("iterations", iterations)
    max_dev = as_vector("max_deviation", max_deviation, size=n, item="joint")
    if np.any(max_dev <= 0):
        raise ValueError(f"max_deviation: expected positive values, got {max_dev}")
    patience = None if patience is None else as_count("patience", patience, minimum=1)
    q_cutoff = None if q_cutoff is None else as_positive("q_cutoff", q_cutoff)
    if q_cutoff is not None and q_cutoff >= 0.5 / robot.dt:
        raise ValueError(f"q_cutoff: expected a frequency below the Nyquist frequency {0.5 / robot.dt:g} Hz, got {q_cutoff} Hz")
    kinematics = kinematics if kinematics is not None else getattr(robot, "kinematics", None)
    if kinematics is not None and not callable(getattr(kinematics, "position", None)):
        raise TypeError(f"kinematics: expected a pathlearn.kinematics.Kinematics (with position(q)), got {type(kinematics).__name__}")
    if sensor is not None:
        if not isinstance(sensor, TcpSensor):
            raise TypeError(f"sensor: expected a pathlearn.TcpSensor (with measure(run) -> TcpMeasurement), got {type(sensor).__name__}")
        if kinematics is None:
            raise ValueError("kinematics: learning from a sensor needs the robot's kinematics (the robot has none: pass kinematics=)")
    if sensed_joints is not None:
        if sensor is None:
            raise ValueError("sensed_joints: only meaningful with a sensor, got sensor=None")
        sensed_joints = tuple(sorted({as_count("sensed_joints", j) for j in np.atleast_1d(sensed_joints).tolist()}))
        if not sensed_joints or sensed_joints[-1] >= n:
            raise ValueError(f"sensed_joints: expected joints among 0..{n - 1}, got {sensed_joints}")
    if sensor is not None and sensor_bandwidth is not None:
        sensor_bandwidth = as_positive("sensor_bandwidth", sensor_bandwidth)
        if sensor_bandwidth >= 0.5 / robot.dt:
            raise ValueError(f"sensor_bandwidth: expected a frequency below the Nyquist frequency {0.5 / robot.dt:g} Hz, got {sensor_bandwidth} Hz")
    resolution = as_vector("robot.resolution", robot.resolution, size=n, item="joint")
    noise = np.maximum.reduce([model.noise_std, resolution / np.sqrt(12.0), np.full(n, 1e-12)])
    robot_noise = as_vector("robot.noise_std", getattr(robot, "noise_std", 0.0), size=n, item="joint")
    floor = np.maximum(np.hypot(resolution / np.sqrt(12.0), robot_noise), 1e-12)  # rms of what the encoders add
    trials = Corrector(q_des, robot.limits, robot.dt, max_dev, q_cutoff, from_rest=from_rest)

    runs: list[Run] = []
    history: list[Iteration] = []
    measurements: list[TcpMeasurement] = []

    def record(commands, best_crit, limited, update, actions):
        nonlocal noise, floor
        run = _checked_run(robot, robot.execute(commands), commands)
        runs.append(run)
        alignment = encoders = None
        if sensor is None:
            err = q_des - run.measured
            cart = path_errors(kinematics, q_des, run.measured) if kinematics is not None else None
            crit = float(np.sum(np.mean(err**2, axis=0) / noise**2))
        else:
            err, cart, encoders, alignment, seen_joints, tcp_noise = sensed(run)
            if not history:  # the sensor's noise, mapped onto the joints, is a floor of theirs
                noise = np.maximum(noise, sensor_floor)
                floor = np.hypot(floor, sensor_floor)
            # what the sensor saw of the TCP, and the joints it does not see
            unseen = [j for j in range(n) if j not in seen_joints]
            crit = float(len(seen_joints) * np.mean(cart.pose**2) / tcp_noise**2 + np.sum(np.mean(err[:, unseen] ** 2, axis=0) / noise[unseen] ** 2))
        accepted = crit < best_crit
        history.append(
            Iteration(
                len(history), accepted, crit, np.mean(np.abs(err), axis=0), np.max(np.abs(err), axis=0), limited, update, cart, actions, encoders, alignment
            )
        )
        return err, crit, accepted

    sensor_floor = np.zeros(n)

    def sensed(run: Run):
        """(joint errors, sensed Cartesian errors, encoder Cartesian errors, alignment, the joints
        the sensed error is mapped onto, the sensor's noise per row in m) of ``run``."""
        nonlocal sensor_floor
        measurement = sensor.measure(run)  # type: ignore[union-attr]
        if not isinstance(measurement, TcpMeasurement):
            raise TypeError(f"sensor: measure() returned {type(measurement).__name__}, expected a pathlearn.TcpMeasurement")
        measurements.append(measurement)
        alignment = align(measurement, run, kinematics)
        joints = sensed_joints if sensed_joints is not None else (tuple(range(n)) if alignment.orientation is not None else ARM_JOINTS)
        view = sensed_errors(
            kinematics,
            q_des,
            run.measured,
            alignment.position,
            alignment.valid,
            joints=joints,
            dt=robot.dt,
            bandwidth=sensor_bandwidth,
            orientation=alignment.orientation,
        )
        per_row = alignment.residual_std / np.sqrt(max(measurement.n_samples / max(alignment.n_valid, 1), 1.0))
        sensor_floor = view.noise_gain * per_row
        seen = path_errors(kinematics, q_des, run.measured, p_actual=view.position)
        cart = PathErrors(joint=np.abs(view.joint), pose=seen.pose, path=seen.path, trailing=seen.trailing)
        return view.joint, cart, path_errors(kinematics, q_des, run.measured), alignment, joints, max(float(per_row), LS_FLOOR)

    best_err, best_crit, _ = record(q_des, np.inf, (), None, ())
    best, reference, since_progress = 0, best_crit, 0
    step = np.ones(n)
    current = model  # the model the corrections are computed with; joints refined from the runs replace theirs
    choices: list = [None] * n  # PriorChoice of each joint once the first correction is made
    du = None  # correction from the best run, recomputed when the best changes
    refined_at = [1] * n  # number of runs when each joint's model was last refined (new data: more runs)
    bound = np.zeros(n, dtype=bool)  # joints whose step the speed/acceleration limits reduced in the last trial
    suspects: dict[int, str] = {}  # joints whose error did not fall in the last trial -> why they are looked at

    def rms_best(j: int) -> float:
        return float(np.sqrt(np.mean(best_err[:, j] ** 2)))

    def look_at(stalled: dict[int, str]) -> tuple[list[int], list[str]]:
        """Joints above their noise level whose error the learning does not bring down
        (``stalled``: joint -> what was seen), and why: the search for the prior stuck (it is
        searched afresh), or the model wrong (refined from every run so far). What explains the
        best run's error better by ``_EVIDENCE_MARGIN`` replaces the joint's model and choice.
        Returns (joints whose correction changed, notes)."""
        nonlocal current
        changed, notes = [], []
        for j, seen in sorted(stalled.items()):
            e = best_err[::stride, j]
            level = f"joint {j} stalled at {rms_best(j) * 1e3:.3g} mrad rms, {rms_best(j) / floor[j]:.0f}x its noise level ({seen})"
            if bound[j]:  # the limits, or a model whose inverse asks for more than the path needs
                level += "; its speed/acceleration limits reduced the last correction"
            old = choices[j]
            options = [("the prior searched afresh", current, choose_prior(e, current.g[j], current.n_t[j]))]
            why = ""
            if len(runs) > refined_at[j]:  # a run since the last refinement: new data for the model
                refined_at[j] = len(runs)
                try:
                    candidate = refine(current, [r.command for r in runs], [r.measured for r in runs], reference=best, joints=(j,))
                except (ExcitationError, ShapeError) as exc:
                    why = f"; no model can be refined from the runs ({exc})"
                else:
                    what = f"model refined from runs 0-{len(runs) - 1} (n_t {current.n_t[j]} -> {candidate.n_t[j]}, n_g {current.n_g[j]} -> {candidate.n_g[j]})"
                    for start in (old, None):
                        options.append((what, candidate, choose_prior(e, candidate.g[j], candidate.n_t[j], start=start)))
            what, model_j, choice = max(options, key=lambda option: option[2].log_evidence)
            gain = choice.log_evidence - old.log_evidence
            if gain > _EVIDENCE_MARGIN:
                if model_j is not current:
                    current = _with_joint(current, model_j, j)
                choices[j] = choice
                step[j] = 1.0
                changed.append(j)
                notes.append(
                    f"{level}: {what}, explains {100 * max(_explained(choice, e), 0.0):.0f} % of the error (log evidence {gain:+.0f}); step reset to 1"
                )
            else:
                notes.append(f"{level}: neither a fresh prior search nor a model refined from the runs explains it better{why}; step {step[j]:g}")
        return changed, notes

    stop_reason = f"{iterations} iterations done"
    try:
        with tqdm(total=iterations, desc="learn_path", unit="run", disable=not progress) as bar:
            for _ in range(iterations):
                actions: list[str] = []
                if du is None:
                    choices = _corrections(best_err, current, stride, choices)
                    du = np.stack([_to_command_grid(c.du, q_des.shape[0], stride) for c in choices], axis=1)
                    for j in range(n):  # a model that explains little of an error above the noise cannot correct it
                        share = _explained(choices[j], best_err[::stride, j])
                        if rms_best(j) > _ABOVE_NOISE * floor[j] and share < _MIN_EXPLAINED:
                            suspects.setdefault(j, f"the model explains {100 * max(share, 0.0):.0f} % of its error")
                if suspects:
                    changed, actions = look_at(suspects)
                    suspects = {}
                    if changed:
                        du = du.copy()
                        for j in changed:
                            du[:, j] = _to_command_grid(choices[j].du, q_des.shape[0], stride)
                # eq. (3): u_new = u + step · Δu from the best commands u, per joint step, then made
                # feasible (clamped, or the step reduced locally) for the limits and max_deviation
                trial, notes, bound = trials.make(runs[best].command, step * du)
                if trial is None:
                    stop_reason = notes[-1]
                    break
                update = Update(
                    noise_std=np.array([c.noise_std for c in choices]),
                    prior_std=np.array([c.prior_std for c in choices]),
                    smoothness=np.array([c.smoothness for c in choices]),
                    step=step.copy(),
                )
                err, crit, accepted = record(trial, best_crit, notes, update, tuple(actions))
                fell = np.mean(err**2, axis=0) < np.mean(best_err**2, axis=0)
                for j in map(int, np.nonzero(~fell)[0]):
                    if rms_best(j) > _ABOVE_NOISE * floor[j]:
                        suspects[j] = "its error did not fall in the last trial"
                step = np.where(fell, np.minimum(2.0 * step, 1.0), 0.5 * step)
                if accepted:
                    best, best_err, best_crit, du = len(runs) - 1, err, crit, None
                if best_crit < (1.0 - _PROGRESS) * reference:
                    reference, since_progress = best_crit, 0
                else:
                    since_progress += 1
                bar.update(1)
                bar.set_postfix(best=f"{np.max(history[best].joint_mean) * 1e3:.3g} mrad", refresh=False)
                if patience is not None and since_progress >= patience:
                    stop_reason = f"the error stopped falling ({patience} iterations without a 1 % drop)"
                    break
                if patience is not None and np.all(step < _MIN_STEP):
                    stop_reason = f"the step fell below {_MIN_STEP:g} on every joint"
                    break
    except (Exception, KeyboardInterrupt) as exc:  # nothing is lost: the runs so far ride on the error
        if len(history) < len(runs):  # the sensor failed on the last run: keep the runs it saw
            runs.pop()
        exc.learned = LearnResult(tuple(runs), tuple(history), best, f"stopped: {type(exc).__name__}: {exc}", measurements=tuple(measurements[: len(runs)]))  # type: ignore[union-attr]
        raise
    above = [j for j in range(n) if rms_best(j) > _ABOVE_NOISE * floor[j]]
    speed_scale, held = 1.0, [j for j in above if bound[j]]
    if held:  # what the learning would send next, unreduced: which speed scale makes it fit
        if du is None:
            choices = _corrections(best_err, current, stride, choices)
            du = np.stack([_to_command_grid(c.du, q_des.shape[0], stride) for c in choices], axis=1)
        needs = {j: need for j, need in _needed_scale(runs[best].command + du, robot.limits, robot.dt, held, from_rest).items() if need[0] < 1.0}
        if needs:
            speed_scale = min(need[0] for need in needs.values())
            parts = [
                f"joint {j} would need {ratio:.2g}x its {limit} limit (its error stays at {rms_best(j) * 1e3:.3g} mrad rms)"
                for j, (_, limit, ratio) in sorted(needs.items())
            ]
            stop_reason += (
                f"; the joint limits hold the learning back: {', '.join(parts)} to follow this path; run it slower: "
                f"at speed_scale {speed_scale:.3g} (pathlearn.paths.retime, {1 / speed_scale:.3g}x the duration) the commands fit"
            )
            above = [j for j in above if j not in needs]
    if above:
        stop_reason += "; above their noise level: " + ", ".join(
            f"joint {j} at {rms_best(j) * 1e3:.3g} mrad rms ({rms_best(j) / floor[j]:.0f}x)" for j in above
        )
    return LearnResult(
        runs=tuple(runs), history=tuple(history), best_iteration=best, stop_reason=stop_reason, speed_scale=speed_scale, measurements=tuple(measurements)
    )
