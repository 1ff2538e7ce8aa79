"""``pathlearn fit``: the feedforward filter of eq. (4) from paths and the commands learned for them."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ..io import FORMATS
from ..sensing.static import MIN_REST_SAMPLES, SETTLE
from ._common import as_flags, command_file, in_file_terms, joint_path, log_file, note, npz_output, reading, robot, same_period

EPILOG = """\
Give pairs PATH LEARNED: a path (joint `time, q_1..q_n` in rad, or degrees with --degrees; or
Cartesian `time, x, y, z[, qw, qx, qy, qz]` with --robot for its kinematics), resampled to the
model's command period, and what was learned for it: the .npz of `pathlearn learn` (its best
commands; it must have learned this path), or a command file `time, command_1..command_n` (rad,
or degrees with --degrees) at that period, of as many rows. With --robot the paths are checked
against its limits. Writes pl.Feedforward(n_w=...).fit(paths, learned, model=...) with
Feedforward.save. Commands learned from a sensor (`pathlearn learn --sensor-log`) carry the gears'
static deflection: the filter then gets its static term (Feedforward(static="auto")), which needs
the robot file's kinematics (--robot).

A static calibration gives that term its prior over the workspace: run the motion of `pathlearn
calibration` on the robot while the sensor records, and give the run's log (`time, command_i,
measured_i`, as identify reads it; --degrees, --calibration-columns) as --calibration-log and the
sensor's log of it (`time, x, y, z[, qw, qx, qy, qz]`, its own clock, m or --sensor-unit mm) as
--calibration-sensor-log. The rests are found where the commands stay constant and averaged from
0.3 s after the robot stopped (pl.sensing.static_deflection, with --robot's kinematics), and the
filter is fitted with deflection= (its static term on), e.g. `--calibration-log cal-log.csv
--calibration-sensor-log tracker/cal.csv --sensor-unit mm`. The paths are best learned from the
sensor too (`pathlearn learn --sensor-log`): commands learned from the encoders carry no deflection.

example:
  pathlearn fit path.csv learned.npz --model model.npz --robot robot.toml -o ff.npz
"""

#: m: the largest deflection a static calibration may find at a rest (gravity bends gears by a few mm;
#: more is a sensor log of another run, or in another frame or unit).
MAX_DEFLECTION = 0.02
#: rad: a LearnResult learned the path read when its first commands (the path itself) are this close to it.
SAME_PATH = 1e-9


def run(args) -> int:
    from .._validation import as_count, as_positive

    out = npz_output("-o", args.output, args.force)
    if len(args.pairs) % 2:
        raise ValueError(f"expected pairs PATH LEARNED, got {len(args.pairs)} file name{'' if len(args.pairs) == 1 else 's'}")
    n_w = as_count("--n-w", args.n_w, minimum=1)
    prior_std = as_positive("--prior-std", args.prior_std)
    _check_calibration_flags(args)
    import pathlearn as pl

    with reading("--model"):
        model = pl.JointModels.load(args.model)
    dt = model.command_dt
    bot = None if args.robot is None else robot(args.robot)
    if bot is not None:
        same_period(f"--model: {args.model}", "identified from commands", dt, "the robot's period", bot.dt, source=args.robot)
    if args.calibration_log is not None:
        if bot is None or getattr(bot, "kinematics", None) is None:
            has = "a robot file with [kinematics] (--robot)" if bot is None else f"[kinematics] in the robot file, which {args.robot} has not"
            raise ValueError(f"--robot: the static calibration (--calibration-log) is seen through the robot's kinematics: it needs {has}")
    paths, learned = [], []
    for path_name, learned_name in zip(args.pairs[::2], args.pairs[1::2]):
        q, path = joint_path("path", path_name, dt, bot=bot, degrees=args.degrees, robot_file=args.robot)
        commands = _learned_commands(learned_name, q, path_name, path.start_time, dt, args)
        paths.append(q)
        learned.append(commands)
    deflection = None if args.calibration_log is None else _calibration(args, bot)
    sensed = any(isinstance(x, pl.LearnResult) and x.sensed for x in learned)
    if deflection is not None:
        for name, x in zip(args.pairs[1::2], learned):
            if isinstance(x, pl.LearnResult) and not x.sensed:
                print(
                    f"pathlearn: warning: {name}: learned from the encoders, whose commands carry no static deflection: the static term is fitted "
                    "to them too, and is pulled towards none along that path; learn it with --sensor-log",
                    file=sys.stderr,
                )
    try:
        kinematics = getattr(bot, "kinematics", None) if sensed or deflection is not None else None
        if sensed and kinematics is None:
            raise ValueError("--robot: the commands were learned from a sensor, so the filter gets a static term, which needs the robot file's kinematics")
        ff = pl.Feedforward(n_w=n_w, prior_std=prior_std).fit(paths, learned, model=model, kinematics=kinematics, deflection=deflection)
    except ValueError as exc:
        raise as_flags(exc, {"n_w": "--n-w", "prior_std": "--prior-std", "kinematics": "--robot", "deflection": "--calibration-log"}) from None
    written = ff.save(out)
    sources = (["learned from a sensor"] if sensed else []) + ([] if deflection is None else [f"the static calibration's {_rests(deflection)}"])
    static = "" if ff.static_ == "none" else f" and a static term (gravity through the gears: {' and '.join(sources)})"
    print(f"fitted {ff.r_.shape[0]} joints, {ff.r_.shape[1]} taps each{static}, on {len(paths)} path{'' if len(paths) == 1 else 's'}; wrote {written}")
    return 0


def _rests(deflection) -> str:
    return f"{deflection.n_rests} rest{'' if deflection.n_rests == 1 else 's'}"


def _check_calibration_flags(args) -> None:
    """Both calibration logs or neither, and their options only with them."""
    log, sensor = args.calibration_log is not None, args.calibration_sensor_log is not None
    if log != sensor:
        given, missing = ("--calibration-log", "--calibration-sensor-log") if log else ("--calibration-sensor-log", "--calibration-log")
        raise ValueError(
            f"{missing}: a static calibration needs both the robot's log of the calibration motion (--calibration-log) and the sensor's log "
            f"of it (--calibration-sensor-log); got only {given}"
        )
    for flag, value, owner in (
        ("--sensor-unit", args.sensor_unit, "--calibration-sensor-log"),
        ("--calibration-columns", args.calibration_columns, "--calibration-log"),
    ):
        if value is not None and not log:
            raise ValueError(f"{flag}: names how to read {owner}, which is not given")


def _calibration(args, bot):
    """The static deflection of the calibration run logged in ``args.calibration_log`` as the
    sensor logged in ``args.calibration_sensor_log`` saw it (through ``bot.kinematics``); what it
    found printed."""
    import pathlearn as pl

    from ..io.tcp_logs import _HINT as SENSOR_HINT
    from ..sensing.static import static_deflection

    log_name, sensor_name = args.calibration_log, args.calibration_sensor_log
    run = log_file("--calibration-log", log_name, degrees=args.degrees, spec=args.calibration_columns, columns_flag="--calibration-columns")
    n_joints = 6  # pathlearn's kinematics are six-joint arms
    if run.n_joints != n_joints:
        raise ValueError(
            f"--calibration-log: {log_name}: {run.n_joints} joints (command_1 .. command_{run.n_joints}), the robot's kinematics ({args.robot}) has {n_joints}"
        )
    with reading("--calibration-sensor-log"):
        try:
            measurement = pl.io.read_tcp_log(sensor_name, unit=args.sensor_unit or "m")
        except pl.FormatError as exc:  # no --columns for the sensor's log: the library's hint is not ours
            raise pl.FormatError(str(exc).replace(SENSOR_HINT, "; a sensor log has time, x, y, z[, qw, qx, qy, qz]")) from None
    _check_unit(args, measurement, run, bot.kinematics)
    try:
        deflection = static_deflection(measurement, run, bot.kinematics)
    except ValueError as exc:
        name, _, rest = str(exc).partition(": ")
        if name == "run":
            raise ValueError(f"--calibration-log: {log_name}: {in_file_terms(rest)}; is it the log of the motion of pathlearn calibration?") from None
        raise ValueError(f"--calibration-sensor-log: {sensor_name}: {in_file_terms(rest if name == 'measurement' else str(exc))}") from None
    offsets = 1e3 * deflection.distance
    if offsets.max() > 1e3 * MAX_DEFLECTION:
        k = int(np.argmax(offsets))
        raise ValueError(
            f"--calibration-sensor-log: {sensor_name}: at the rest {int(np.argmax(_rest_rows(run, deflection.pose[k]))) * run.dt:.6g} s "
            f"after the first row of {log_name} the encoders' TCP and the sensor's differ by {offsets[k]:.4g} mm, more than gravity bends a robot's gears "
            f"({1e3 * MAX_DEFLECTION:g} mm): is the sensor's log of this run, in the robot's base frame, in the unit of --sensor-unit?"
        )
    print(
        f"calibration: {_rests(deflection)} in {log_name} seen by {sensor_name}: deflection {offsets.mean():.3f} mm on average, "
        f"{offsets.max():.3f} mm at most (TCP, encoders minus sensor)"
    )
    if deflection.unseen:
        print(
            f"pathlearn: warning: {deflection.unseen} of the {deflection.n_rests + deflection.unseen} rests in {log_name} left out: "
            f"fewer than {MIN_REST_SAMPLES} rows the sensor saw from "
            f"{SETTLE:g} s after the robot stopped (was it out of the sensor's sight?)",
            file=sys.stderr,
        )
    return deflection


def _check_unit(args, measurement, run, kinematics) -> None:
    """Refuse a sensor log whose TCP is a thousand times as far from the base as the encoders'
    (or a thousandth): its unit is not ``--sensor-unit``'s."""
    sensed = float(np.median(np.linalg.norm(measurement.position, axis=1)))
    encoders = float(np.median(np.linalg.norm(kinematics.position(np.asarray(run.measured)), axis=1)))
    if not encoders > 0:
        return
    ratio = sensed / encoders
    unit = args.sensor_unit or "m"
    if ratio > 100 or ratio < 0.01:
        other = {"m": "mm", "mm": "m"}[unit]
        raise ValueError(
            f"--calibration-sensor-log: {args.calibration_sensor_log}: read in {unit}, its TCP is {sensed:.3g} m from the robot's base (median), "
            f"the encoders' {encoders:.3g} m; if it is in {other}, use --sensor-unit {other}"
        )


def _rest_rows(run, pose) -> np.ndarray:
    """Rows (N,) bool of ``run`` whose encoders are within 1 mrad of ``pose`` (rad)."""
    return np.all(np.abs(np.asarray(run.measured) - pose) < 1e-3, axis=1)


def _learned_commands(name: str, q, path_name: str, start: float, dt: float, args):
    """What was learned for the path ``q`` (of file ``path_name``, first time ``start``) at
    ``dt`` s: a LearnResult file's result (its first run must be ``q``), or a command table's
    commands."""
    import pathlearn as pl

    if Path(name).suffix.lower() in FORMATS:
        commands, _ = command_file("learned", name, dt, owner="the model's command period", source=args.model, degrees=args.degrees)
        learned_for = None  # a table does not say which path it was learned for
    else:  # a LearnResult: name.npz, or name itself
        with reading("learned"):
            result = pl.LearnResult.load(name)
        same_period(name, "learned with commands", result.best_run.dt, "the model's command period", dt, source=args.model)
        if result.stop_reason.startswith("stopped:"):
            print(f"pathlearn: warning: {name}: learning was {note(result.stop_reason, dt=dt, start=start)}; fitting to its best run so far", file=sys.stderr)
        commands, learned_for = result.commands, np.asarray(result.runs[0].command)
    if commands.shape != q.shape:
        raise ValueError(f"{name}: {commands.shape} commands (rows, joints), expected {q.shape} like {path_name} at {dt * 1e3:g} ms")
    if learned_for is None:
        return commands
    _same_path(name, learned_for, path_name, np.asarray(q), start, dt, args.degrees)
    return result


def _same_path(name: str, learned_for, path_name: str, q, start: float, dt: float, degrees: bool) -> None:
    """Refuse a LearnResult ``name`` that learned another path than ``q`` (of ``path_name``): its
    first run's commands are the path it learned."""
    difference = np.abs(learned_for - q)
    if difference.max() <= SAME_PATH:
        return
    k, j = (int(i) for i in np.unravel_index(np.argmax(difference), difference.shape))
    text = in_file_terms(
        f"{name}: learned another path than {path_name}: the path it learned (its first run's commands) differs from it by up to "
        f"{difference[k, j]:.3g} rad (sample {k}, joint {j}); give each path with what was learned for it",
        dt=dt,
        start=start,
    )
    if not degrees and np.abs(learned_for - np.radians(q)).max() <= 1e-6:
        text += f"; in degrees {path_name} would be that path: if it is in degrees, use --degrees"
    raise ValueError(text)


def add(sub, formatter) -> None:
    p = sub.add_parser("fit", help="fit the feedforward filter of eq. (4) to paths and their learned commands", formatter_class=formatter, epilog=EPILOG)
    p.add_argument(
        "pairs",
        nargs="+",
        metavar="PATH LEARNED",
        help="a path file and what was learned for it (.npz of pathlearn learn, or a command file); more pairs may follow",
    )
    p.add_argument("--model", required=True, help="the identified model (JointModels.save, .npz)")
    p.add_argument("--robot", default=None, help="the robot description (TOML), for Cartesian paths, the limits and a check of the period")
    p.add_argument("--n-w", type=int, default=7, help="taps of the filter per joint (default 7)")
    p.add_argument("--prior-std", type=float, default=1.0, help="prior standard deviation of the coefficients (default 1.0)")
    p.add_argument("-o", "--output", required=True, help="the filter file to write (.npz appended if missing)")
    p.add_argument("--degrees", action="store_true", help="the angles of the joint paths and command files are in degrees (a learn .npz is in rad)")
    p.add_argument("--calibration-log", default=None, metavar="LOG", help="the robot's log of the static calibration's motion (pathlearn calibration)")
    p.add_argument(
        "--calibration-sensor-log", default=None, metavar="TCPLOG", help="the external sensor's log of that motion (time, x, y, z[, qw, qx, qy, qz])"
    )
    p.add_argument("--sensor-unit", choices=("m", "mm"), default=None, help="the unit of --calibration-sensor-log's x, y, z (default m)")
    p.add_argument("--calibration-columns", default=None, metavar="SPEC", help="--calibration-log's column names, e.g. 'time=t,command=cmd_{},measured=act_{}'")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.set_defaults(run=run)
