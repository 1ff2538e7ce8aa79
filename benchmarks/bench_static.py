"""The feedforward's static term (gravity through elastic gears) on Table 2's paths, in TRUE
(link-side) errors: prints, asserts nothing.

    PYTHONPATH=src python benchmarks/bench_static.py [--seed 0] [--iterations 20] [--prior-std 7e-5]
                                                     [--calibration 80] [--no-ideal] [--validation]

Issue 12's goal: a feedforward trained on one path learned from an external sensor, the sensor
removed, gives every Table 2 path a true mean pose error <= 0.2 mm. As the demo
(``pathlearn.reports.demo``): the joint models are identified at 16 ms from the encoders of
``pl.training_motion``; the training path is Table 2's first (horizontal + vertical circles,
gripper upside, 500 mm/s), learned for ``--iterations`` with the simulated laser tracker
(``pl.sim.LaserTracker(kin, seed=1, clock_offset=0.37)``: 1 kHz, 15 um noise, a clock the
learning aligns) and, unless ``--no-ideal``, with an ideal sensor (:class:`TrueJoints`: the
simulator's true link positions as ``measured``; no noise, no clock, every joint). Fitted to
each: ``ours``, ``pl.Feedforward(**demo.OURS_SENSED)`` (``n_w=7, prior="model", n_r=11, direction="held"``; the
encoder-learned column ``demo.OURS``) with ``prior_runs=`` the
identification run (``demo.fit_ours``), without a static term and with ``static="gravity"`` (each
joint's 24 coefficients on the gravity regressor) at each ``--prior-std`` (``static_prior_std``,
rad), and with that and a static calibration (``--calibration`` rests at random poses,
``pl.sensing.calibration_poses(robot, n, seed=seed)``, seen by the same sensor:
``pl.sensing.static_deflection``, given to ``fit(..., deflection=)``; 0 skips it). A variant with one set of link parameters shared by the joints and one compliance per joint
(fitted by alternating least squares) was tried: it recovers the stiffness ratios from clean
static data, but on the tracker-learned commands it was worse on the validation paths (mean 0.140
against 0.118 mm at 7e-5: the dynamic deflection left in the learned commands follows the same
phase as the gravity regressor on one path) and was not kept.

Each is applied to Table 2's ten paths (and, with a calibration, to the suite's 15 kg test paths
of ``pathlearn.reports.generalization``: other shapes, speeds and regions) (commands brought inside the limits as the demo does) and
executed on the plain robot; the figure is ``pl.metrics.path_errors(kin, q_des, run.true)
.pose.mean()`` in mm. For reference: ours fitted to ENCODER-learned commands (Table 2 today);
the encoder-side errors of the runs with the static term (expected near the gears' deflection,
about 1 mm: the encoders read what the gears bend); and the static term alone, held at each
path's first pose. ``--validation``: how ``static_prior_std``'s default was chosen: the static
term at several values on the validation paths of ``pathlearn.reports.generalization`` (15 kg;
Table 2 was not looked at).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import pathlearn as pl
from pathlearn.kinematics.gravity import static_term
from pathlearn.learning import within_limits
from pathlearn.reports import demo
from pathlearn.reports import experiments as ex
from pathlearn.reports.generalization import SUITE, TRAIN_PAYLOAD, joints_of, robot_for

#: rad, the values of static_prior_std --validation compares.
VALIDATION_STDS = (3e-5, 5e-5, 7e-5, 1e-4, 2e-4, 3e-4)
#: (n_w, n_r) of ours that --validation compares for sensor-learned commands.
TAPS = ((7, 11), (9, 15), (11, 11), (11, 19))
#: The static terms compared (column labels).
KINDS = {"gravity": "static"}
#: The issue's tracker: 1 kHz, 15 um noise, its clock 0.37 s off (the learning aligns it).
TRACKER = {"seed": 1, "clock_offset": 0.37}


class TrueJoints:
    """The simulated robot seen through an ideal external sensor: ``measured`` is the true link
    position (what a tracker would give after mapping the tool's pose back to joints)."""

    def __init__(self, robot):
        self.robot = robot
        self.n_joints, self.dt, self.limits, self.resolution = robot.n_joints, robot.dt, robot.limits, robot.resolution
        self.kinematics = robot.kinematics

    def execute(self, commands) -> pl.Run:
        run = self.robot.execute(commands)
        return pl.Run(dt=run.dt, command=run.command, measured=run.true, true=run.true)


def table2_paths(robot) -> list[tuple[str, int, np.ndarray]]:
    return [(name, speed, ex.joint_path(robot, name, speed)[1]) for name, (_, _, speeds) in ex.TABLE2_PATHS.items() for speed in speeds]


def errors(robot, ff, paths) -> tuple[np.ndarray, np.ndarray]:
    """Per path the (true, encoder) mean pose error (mm) of the feedforward's commands on ``robot``."""
    kin, out = robot.kinematics, []
    for _, _, q in paths:
        u, _ = within_limits(q, ff.apply(q), robot.limits, robot.dt)
        run = robot.execute(u)
        out.append((pl.metrics.path_errors(kin, q, run.true).pose.mean(), pl.metrics.path_errors(kin, q, run.measured).pose.mean()))
    return 1e3 * np.array(out).T


def validation_errors(ff, kin, group: str = "validation") -> np.ndarray:
    """Mean true pose error (mm) of ``ff`` on each path of the suite's ``group`` with the training payload."""
    out = []
    for i, case in enumerate(SUITE):
        if case.group != group or case.payload != TRAIN_PAYLOAD:
            continue
        robot = robot_for(i, 0, case.payload)
        q = joints_of(case, robot)
        u, _ = within_limits(q, ff.apply(q), robot.limits, robot.dt)
        out.append(1e3 * pl.metrics.path_errors(kin, q, robot.execute(u).true).pose.mean())
    return np.array(out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--prior-std", default="7e-5", help="comma-separated static_prior_std values, rad")
    parser.add_argument("--calibration", type=int, default=demo.CALIBRATION_POSES, help="rests of the static calibration (0: none)")
    parser.add_argument("--no-ideal", action="store_true", help="skip the learning from the ideal sensor (the true joints)")
    parser.add_argument("--validation", action="store_true", help="also the validation paths that chose static_prior_std")
    args = parser.parse_args(argv)
    stds = [float(x) for x in args.prior_std.split(",")]
    t0 = time.perf_counter()
    robot = pl.sim.ManutecR3(seed=args.seed)
    kin = robot.kinematics
    model, identification = demo.identify_model(robot, args.seed)
    paths = table2_paths(robot)
    encoder = demo.learn_training_path(robot, model, args.iterations, progress=False)
    q_train = encoder.q_des

    def pose(q, run_part):
        return 1e3 * pl.metrics.path_errors(kin, q, run_part).pose.mean()

    print(f"seed {args.seed}, {args.iterations} learning iterations; training path: {ex.TRAINING_PATH} at {demo.TRAINING_SPEED} mm/s")
    print(
        f"  learned from the encoders: true {pose(q_train, encoder.learned.best_run.true):.3f} mm, encoders {pose(q_train, encoder.learned.best_run.measured):.3f} mm"
    )
    sensors = {"tracker": pl.sim.LaserTracker(kin, **TRACKER)}
    learned = {"tracker": pl.learn_path(robot, q_train, model, iterations=args.iterations, sensor=sensors["tracker"], progress=False)}
    if not args.no_ideal:
        learned["ideal"] = pl.learn_path(TrueJoints(robot), q_train, model, iterations=args.iterations, progress=False)
    for tag, result in learned.items():
        best = result.best_run
        print(
            f"  learned from the {tag}: true {pose(q_train, best.true):.3f} mm (first run {pose(q_train, result.runs[0].true):.3f} mm), encoders {pose(q_train, best.measured):.3f} mm"
        )

    def fit(commands, kind="none", std=7e-5, deflection=None, settings=demo.OURS_SENSED):
        """Ours (for sensor-learned commands, unless ``settings``) fitted to the training path's ``commands``."""
        ff = pl.Feedforward(**settings, static=kind, static_prior_std=std)
        extra = {} if kind == "none" else {"kinematics": kin, "deflection": deflection}
        return ff.fit(q_train, commands, model=model, prior_runs=identification, **extra)

    calibrations = {}
    if args.calibration:
        run = robot.execute(pl.sensing.calibration_motion(robot, pl.sensing.calibration_poses(robot, args.calibration, seed=args.seed)))
        views = {"tracker": sensors["tracker"].measure(run)}
        if "ideal" in learned:  # the true TCP at every row, on the controller's clock
            views["ideal"] = pl.TcpMeasurement(np.arange(run.n_samples) * run.dt, kin.position(np.asarray(run.true)))
        for tag, view in views.items():  # the ideal view has one sample per row: rows from their neighbours
            calibrations[tag] = pl.sensing.static_deflection(view, run, kin, **({"window": 3 * run.dt} if tag == "ideal" else {}))
        print(f"  static calibration: {calibrations['tracker'].n_rests} rests in {run.n_samples * run.dt:.0f} s")

    columns: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    statics = {}
    columns["ours, encoder-learned"] = errors(robot, fit(encoder.learned.commands, settings=demo.OURS), paths)
    for tag, result in learned.items():
        commands = np.asarray(result.commands)
        columns[f"ours, {tag}-learned"] = errors(robot, fit(commands), paths)
        for std in stds:
            for kind in KINDS:
                ff = fit(commands, kind, std)
                name = f"ours + {KINDS[kind]} {std:g}, {tag}-learned"
                columns[name] = errors(robot, ff, paths)
                statics[name] = ff
                if tag in calibrations:
                    ff = fit(commands, kind, std, calibrations[tag])
                    name = f"ours + {KINDS[kind]} {std:g} + calibration, {tag}-learned"
                    columns[name] = errors(robot, ff, paths)
                    statics[name] = ff
    print(f"  learning and Table 2's runs took {time.perf_counter() - t0:.0f} s")

    names = list(columns)
    width = 52 + 6
    print("\nTRUE mean Cartesian pose error, mm, Table 2's ten paths (columns below):")
    print(f"  {'path':<52} {'mm/s':>4} " + " ".join(f"{f'[{k}]':>6}" for k in range(len(names))))
    for i, (name, speed, _) in enumerate(paths):
        print(f"  {name[:52]:<52} {speed:4d} " + " ".join(f"{columns[c][0][i]:6.3f}" for c in names))
    print(f"  {'worst':<{width - 1}}" + " ".join(f"{columns[c][0].max():6.3f}" for c in names))
    print(f"  {'mean':<{width - 1}}" + " ".join(f"{columns[c][0].mean():6.3f}" for c in names))
    for k, c in enumerate(names):
        print(f"  [{k}] {c}")

    static_names = list(statics)
    print("\nthe same runs with the static term at the ENCODERS, mean pose error, mm (they read what the gears bend):")
    print(f"  {'path':<52} {'mm/s':>4} " + " ".join(f"{f'[{names.index(c)}]':>6}" for c in static_names))
    for i, (name, speed, _) in enumerate(paths):
        print(f"  {name[:52]:<52} {speed:4d} " + " ".join(f"{columns[c][1][i]:6.3f}" for c in static_names))

    print(
        "\nthe static term alone: TCP distance (mm) from each path's first pose after 0.5 s at rest, commanded the pose (plain) or the pose + the static term:"
    )
    print(f"  {'path':<52} {'mm/s':>4} {'plain':>6} " + " ".join(f"{f'[{names.index(c)}]':>6}" for c in static_names))
    for name, _, q in paths[::2]:  # the speeds share their first pose
        hold = np.repeat(q[:1], 60, axis=0)

        def off(u, q0=q[0]):
            return 1e3 * float(np.linalg.norm(kin.position(np.asarray(robot.execute(u).true)[-1]) - kin.position(q0)))

        cells = [off(hold + static_term(kin, q[:1], ff.r_g_, ff.r_0_, ff.gravity_)) for ff in statics.values()]
        print(f"  {name[:52]:<52} {'':4} {off(hold):6.3f} " + " ".join(f"{x:6.3f}" for x in cells))

    if calibrations:
        names = [case.shape for case in SUITE if case.group == "test" and case.payload == TRAIN_PAYLOAD]
        print(f"\nthe suite's {TRAIN_PAYLOAD:g} kg test paths (other shapes, speeds, regions), TRUE mean pose error, mm:")
        cells = {}
        for tag, result in learned.items():
            commands = np.asarray(result.commands)
            cells[f"{tag}-learned, ours"] = validation_errors(fit(commands), kin, "test")
            cells[f"{tag}-learned, + static"] = validation_errors(fit(commands, "gravity", stds[0]), kin, "test")
            cells[f"{tag}-learned, + static + calibration"] = validation_errors(fit(commands, "gravity", stds[0], calibrations[tag]), kin, "test")
        labels = list(cells)
        print(f"  {'path':<44} " + " ".join(f"{f'[{k}]':>6}" for k in range(len(labels))))
        for i, name in enumerate(names):
            print(f"  {name[:44]:<44} " + " ".join(f"{cells[c][i]:6.3f}" for c in labels))
        print(f"  {'worst':<44} " + " ".join(f"{cells[c].max():6.3f}" for c in labels))
        print(f"  {'mean':<44} " + " ".join(f"{cells[c].mean():6.3f}" for c in labels))
        for k, c in enumerate(labels):
            print(f"  [{k}] {c}")

    if args.validation and calibrations:
        print(
            "\nchoosing ours' taps for sensor-learned commands (with the static term and the calibration): mean (worst) TRUE pose error, mm, on the validation paths"
        )
        for tag, result in learned.items():
            commands = np.asarray(result.commands)
            cells = []
            for n_w, n_r in TAPS:
                settings = {**demo.OURS_SENSED, "n_w": n_w, "n_r": n_r}
                e = validation_errors(fit(commands, "gravity", stds[0], calibrations[tag], settings), kin)
                cells.append(f"n_w {n_w} n_r {n_r}: {e.mean():.4f} ({e.max():.4f})")
            print(f"  {tag}-learned: " + "  ".join(cells))

    if args.validation:
        print(f"\nchoosing static_prior_std: mean (worst) TRUE pose error, mm, on the suite's {TRAIN_PAYLOAD:g} kg validation paths")
        for tag, result in learned.items():
            commands = np.asarray(result.commands)
            plain = validation_errors(fit(commands), kin)
            print(f"  {tag}-learned, ours without a static term: {plain.mean():.3f} ({plain.max():.3f})")
            for kind in KINDS:
                cells = []
                for std in VALIDATION_STDS:
                    e = validation_errors(fit(commands, kind, std), kin)
                    cells.append(f"{std:g}: {e.mean():.3f} ({e.max():.3f})")
                print(f"  {tag}-learned, ours + {KINDS[kind]:<10} " + "  ".join(cells))
    print(f"\ntotal {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
