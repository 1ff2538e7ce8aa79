"""The feedforward's static term (gravity through elastic gears) on Table 2's paths, in TRUE
(link-side) errors: prints, asserts nothing.

    PYTHONPATH=src python benchmarks/bench_static.py [--seed 0] [--iterations 20] [--q-cutoff none,8]
                                                     [--prior-std 2e-4] [--validation]

Issue 12's goal: a feedforward trained on one path learned from an external sensor, the sensor
removed, gives every Table 2 path a true mean pose error <= 0.2 mm. No tracker exists yet, so
the sensor here is the simulator's true link positions: :class:`TrueJoints` wraps the simulated
r3 and returns ``measured = run.true``, so ``pl.learn_path`` learns the commands that make the
LINKS follow the path (an ideal sensor: no noise, no latency, every joint). As the demo
(``pathlearn.reports.demo``): the joint models are identified at 16 ms from the encoders of
``pl.training_motion``; the training path is Table 2's first (horizontal + vertical circles,
gripper upside, 500 mm/s), learned for ``--iterations``, once for each ``--q-cutoff`` (Hz, the
zero-phase Q-filter of ``learn_path``; ``none``: without, the default; without it the learning
chases the gears' 16-41 Hz modes, which the speed limits then hold back). Fitted to it:

- ``eq. (4)``: ``pl.Feedforward(n_w=7)``, the paper's, as the demo fits it;
- ``ours``: ``pl.Feedforward(n_w=7, prior="model", n_r=11)`` with ``prior_runs=`` the
  identification run (``demo.fit_ours``);
- each with ``static="gravity"`` (``fit(..., kinematics=robot.kinematics)``) and each
  ``--prior-std`` (``static_prior_std``, rad).

Each is applied to Table 2's ten paths (commands brought inside the limits as the demo does) and
executed on the plain robot; the figure is ``pl.metrics.path_errors(kin, q_des, run.true)
.pose.mean()`` in mm. For reference: the same two filters fitted to ENCODER-learned commands (the
demo's, Table 2 today); the encoder-side errors of the runs with the static term (expected near
the gears' deflection, about 1 mm: the encoders read what the gears bend); and the static term
alone, held at each path's first pose. ``--validation``: how ``static_prior_std``'s default was
chosen: the static filters at several values on the validation paths of
``pathlearn.reports.generalization`` (15 kg; Table 2 was not looked at).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import pathlearn as pl
from pathlearn.learning import within_limits
from pathlearn.reports import demo
from pathlearn.reports import experiments as ex
from pathlearn.reports.generalization import SUITE, TRAIN_PAYLOAD, joints_of, robot_for

#: rad, the values of static_prior_std --validation compares.
VALIDATION_STDS = (1e-4, 2e-4, 3e-4, 5e-4)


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


def validation_errors(ff, kin) -> np.ndarray:
    """Mean true pose error (mm) of ``ff`` on each validation path of the suite with the training payload."""
    out = []
    for i, case in enumerate(SUITE):
        if case.group != "validation" or case.payload != TRAIN_PAYLOAD:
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
    parser.add_argument("--q-cutoff", default="none,8", help="comma-separated Q-filter cut-offs of the true learning, Hz, or none")
    parser.add_argument("--prior-std", default="2e-4", help="comma-separated static_prior_std values, rad")
    parser.add_argument("--validation", action="store_true", help="also the validation paths that chose static_prior_std")
    args = parser.parse_args(argv)
    cutoffs = [None if x.strip() == "none" else float(x) for x in args.q_cutoff.split(",")]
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
    learned = {}
    for qc in cutoffs:
        result = pl.learn_path(TrueJoints(robot), q_train, model, iterations=args.iterations, q_cutoff=qc, progress=False)
        learned[qc] = result
        best = result.best_run
        print(
            f"  learned from the true positions, q_cutoff {qc}: true {pose(q_train, best.true):.3f} mm (first run {pose(q_train, result.runs[0].true):.3f} mm, "
            f"best iteration {result.best_iteration}), encoders {pose(q_train, best.measured):.3f} mm"
        )

    def fit(commands, label, static=False, std=None):
        extra = dict(static="gravity", static_prior_std=std) if static else {}
        kw = dict(kinematics=kin) if static else {}
        if label == "eq. (4)":
            return pl.Feedforward(n_w=demo.N_W, **extra).fit(q_train, commands, model=model, **kw)
        return pl.Feedforward(n_w=demo.N_W, prior="model", n_r=demo.N_R, **extra).fit(q_train, commands, model=model, prior_runs=identification, **kw)

    columns: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    statics = {}
    for label in ("eq. (4)", "ours"):
        columns[f"{label}, encoder-learned"] = errors(robot, fit(encoder.learned.commands, label), paths)
    for qc, result in learned.items():
        tag = "true-learned" + ("" if qc is None else f", q_cutoff {qc:g} Hz")
        for label in ("eq. (4)", "ours"):
            columns[f"{label}, {tag}"] = errors(robot, fit(result.commands, label), paths)
        for std in stds:
            for label in ("eq. (4)", "ours"):
                ff = fit(result.commands, label, True, std)
                name = f"{label} + static {std:g}, {tag}"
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

        cells = [off(hold + (pl.kinematics.gravity_regressor(kin, q[0]) * ff.r_g_).sum(axis=1) + ff.r_0_) for ff in statics.values()]
        print(f"  {name[:52]:<52} {'':4} {off(hold):6.3f} " + " ".join(f"{x:6.3f}" for x in cells))

    if args.validation:
        print(f"\nchoosing static_prior_std: mean (worst) TRUE pose error, mm, on the suite's {TRAIN_PAYLOAD:g} kg validation paths")
        for qc, result in learned.items():
            for label in ("eq. (4)", "ours"):
                plain = validation_errors(fit(result.commands, label), kin)
                cells = [f"none {plain.mean():.3f} ({plain.max():.3f})"]
                for std in VALIDATION_STDS:
                    e = validation_errors(fit(result.commands, label, True, std), kin)
                    cells.append(f"{std:g}: {e.mean():.3f} ({e.max():.3f})")
                print(f"  q_cutoff {qc}, {label:<8} " + "  ".join(cells))
    print(f"\ntotal {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
