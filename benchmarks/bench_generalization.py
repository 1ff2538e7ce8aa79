"""How well the feedforward trained on ONE path corrects paths it never saw: prints, asserts nothing.

    PYTHONPATH=src python benchmarks/bench_generalization.py [--quick] [--seed 0] [--only paths,plant,r3,paper]

As the paper (sect. 3) and ``pathlearn demo``: on the simulated Manutec r3 (15 kg, ``--seed``)
the model of eq. (1) is identified at 16 ms from ``pl.training_motion`` executed, the commands of
the first path of Table 2 (horizontal + vertical circles, gripper upside, 500 mm/s) are learned
with ``pl.learn_path`` (20 iterations), and the feedforward is fitted to that one path. It is then
applied to the paths of a suite defined below, each planned within 40 % of every joint's speed
and acceleration limit (the table ``paths`` says how much of each it uses):

- the TEST set: the figures the goal is judged on (shapes, speeds 100-600 mm/s, workspace
  regions, a moving wrist, payloads of 5 and 25 kg on a robot trained with 15 kg);
- the VALIDATION set: other paths, the only ones any choice of ours (taps, priors, terms) looked at.

For each path it prints the mean Cartesian pose error (encoders, mm; the paper's criterion) and
the factor over "without" of: the plain path ("without"), eq. (4) as the paper
(``pl.Feedforward(n_w=7)``), ours (``pl.Feedforward(n_w=7, prior="model")``), and learning that
path itself (``learn_path``, 20 iterations). The ablation table shows what each part of "ours"
adds, on both sets. ``plant``: a six-joint linear plant with dead times, trained on a path at one
frequency and tested at others. ``paper``: Table 1's circle and the rows of Table 2, eq. (4) and
ours against the paper's figures. ``--quick``: 5 learning iterations and the first half of each set.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

import pathlearn as pl
from pathlearn.learning import within_limits
from pathlearn.reports import experiments as ex

#: s, the learning period of the demo (twice the 8 ms command period).
PERIOD = 0.016
#: Share of every joint's speed and acceleration limit the suite's paths may use.
MAX_USE = 0.40
#: kg, the payload the feedforward is trained with (the simulator's default).
TRAIN_PAYLOAD = 15.0
ACCEL = 1.5  # m/s², tangential acceleration of the speed profiles


# --------------------------------------------------------------------------- the path suite


def _param(curve: Callable[[np.ndarray], np.ndarray], speed: float, *, orientation, settle=0.5, accel=ACCEL, dt=0.008, name="", tilt=None):
    """A path along ``curve(u)`` (u in [0, 1] -> (n, 3) m) at ``speed`` m/s with the rest-to-rest
    cycloidal profile over its arc length; ``tilt(u)`` -> (n, 3, 3) optionally turns the tool."""
    u = np.linspace(0.0, 1.0, 20001)
    p = curve(u)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    prof = pl.paths.cycloidal_profile(s[-1], speed, accel, dt)
    prof = np.concatenate([prof, np.full(int(round(settle / dt)), prof[-1])])
    uk = np.interp(prof, s, u)
    R0 = pl.paths.orientation_matrix(orientation)
    rot = R0 if tilt is None else tilt(uk) @ R0
    return pl.paths.sampled(curve(uk), dt=dt, orientation=rot if tilt is not None else orientation, name=name)


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((a.size, 3, 3))
    out[:, 0, 0] = 1.0
    out[:, 1, 1], out[:, 1, 2], out[:, 2, 1], out[:, 2, 2] = c, -s, s, c
    return out


def _lissajous(centre, a, b, fa, fb, plane, speed, orientation, name):
    c = np.asarray(centre, float)
    e1, e2 = (np.array(v) for v in pl.paths.PLANES[plane])

    def curve(u):
        th = 2 * np.pi * u
        return c + a * np.sin(fa * th)[:, None] * e1 + b * np.sin(fb * th)[:, None] * e2

    return _param(curve, speed, orientation=orientation, name=name)


def _spiral(centre, r0, r1, turns, rise, speed, orientation, name):
    c = np.asarray(centre, float)

    def curve(u):
        th = 2 * np.pi * turns * u
        r = r0 + (r1 - r0) * u
        return c + np.stack([r * np.cos(th), r * np.sin(th), rise * u], axis=1)

    return _param(curve, speed, orientation=orientation, name=name)


def _zigzag(start, step, across, n, speed, orientation, name, accel=ACCEL):
    """``n`` straight moves, each rest-to-rest (the joints reverse at every vertex)."""
    p = np.asarray(start, float)
    step, across = np.asarray(step, float), np.asarray(across, float)
    pieces = []
    for i in range(n):
        q = p + step + (across if i % 2 == 0 else -across)
        pieces.append(pl.paths.line(p, q, speed, orientation=orientation, accel=accel, settle=0.0 if i < n - 1 else 0.5))
        p = q
    return pl.paths.concatenate(*pieces, name=name)


def _tilting_line(start, end, angle, speed, name):
    a, b = np.asarray(start, float), np.asarray(end, float)
    return _param(lambda u: a + u[:, None] * (b - a), speed, orientation="downside", name=name, tilt=lambda u: _rot_x(angle * np.sin(2 * np.pi * u)))


@dataclass(frozen=True)
class Case:
    """One path of the suite: what it is, which set, the payload of the robot that runs it."""

    name: str
    group: str  # "test" or "validation"
    build: Callable[[], pl.paths.Path]
    orientation: str  # the branch of the inverse kinematics (experiments.Q0)
    payload: float = TRAIN_PAYLOAD


DOWN, UP = "downside", "upside"
SUITE = (
    # ---- test set
    Case(
        "vertical circle (xz) r 150 mm, front, 300 mm/s",
        "test",
        lambda: pl.paths.circle((1.0, 0.0, 0.9), 0.15, 0.3, plane="xz", orientation=DOWN, accel=ACCEL),
        DOWN,
    ),
    Case(
        "rectangle 300x200 mm blended, left, 300 mm/s",
        "test",
        lambda: pl.paths.rectangle((0.6, 0.5, 0.9), 0.3, 0.2, 0.3, corner_radius=0.05, orientation=DOWN, accel=ACCEL),
        DOWN,
    ),
    Case("zigzag, 5 stops, low, 250 mm/s", "test", lambda: _zigzag((0.8, -0.3, 0.55), (0.0, 0.15, 0.0), (0.12, 0.0, 0.0), 4, 0.25, DOWN, "zigzag"), DOWN),
    Case("figure-eight (yz), upside, high, 350 mm/s", "test", lambda: _lissajous((1.0, 0.0, 1.7), 0.2, 0.1, 1, 2, "yz", 0.35, UP, "figure-eight"), UP),
    Case("spiral r 50-200 mm, 2 turns, right, 200 mm/s", "test", lambda: _spiral((0.75, -0.45, 0.75), 0.05, 0.2, 2, 0.1, 0.2, DOWN, "spiral"), DOWN),
    Case(
        "vertical circle (yz) r 150 mm, 600 mm/s", "test", lambda: pl.paths.circle((0.9, 0.0, 1.0), 0.15, 0.6, plane="yz", orientation=DOWN, accel=ACCEL), DOWN
    ),
    Case("long line across, 100 mm/s", "test", lambda: pl.paths.line((0.7, -0.6, 0.9), (0.8, 0.5, 1.2), 0.1, orientation=DOWN, accel=ACCEL), DOWN),
    Case(
        "line, tool tilting +-20 deg (wrist moves), 200 mm/s",
        "test",
        lambda: _tilting_line((0.9, -0.3, 0.9), (0.9, 0.3, 1.0), np.radians(20), 0.2, "tilt"),
        DOWN,
    ),
    Case(
        "rectangle (xz) 250x200 mm, upside, 300 mm/s, 5 kg",
        "test",
        lambda: pl.paths.rectangle((1.0, 0.2, 1.7), 0.25, 0.2, 0.3, plane="xz", corner_radius=0.05, orientation=UP, accel=ACCEL),
        UP,
        5.0,
    ),
    Case(
        "vertical circle (yz) r 120 mm, 450 mm/s, 25 kg",
        "test",
        lambda: pl.paths.circle((0.9, 0.4, 1.1), 0.12, 0.45, plane="yz", orientation=DOWN, accel=ACCEL),
        DOWN,
        25.0,
    ),
    # ---- validation set
    Case("V circle r 200 mm, 300 mm/s", "validation", lambda: pl.paths.circle((0.9, -0.2, 1.1), 0.2, 0.3, orientation=DOWN, accel=ACCEL), DOWN),
    Case("V figure-eight (xz), 250 mm/s", "validation", lambda: _lissajous((0.8, 0.2, 1.0), 0.2, 0.12, 1, 2, "xz", 0.25, DOWN, "figure-eight xz"), DOWN),
    Case(
        "V zigzag (xz), 250 mm/s",
        "validation",
        lambda: _zigzag((1.1, 0.1, 0.7), (0.0, 0.0, 0.12), (-0.15, 0.0, 0.0), 4, 0.25, DOWN, "zigzag xz", accel=1.2),
        DOWN,
    ),
    Case(
        "V rectangle (yz) 300x200 mm, 380 mm/s",
        "validation",
        lambda: pl.paths.rectangle((1.1, -0.1, 1.0), 0.3, 0.2, 0.38, plane="yz", corner_radius=0.05, orientation=DOWN, accel=ACCEL),
        DOWN,
    ),
    Case("V circle r 150 mm, 350 mm/s, 5 kg", "validation", lambda: pl.paths.circle((1.0, -0.3, 0.9), 0.15, 0.35, orientation=DOWN, accel=ACCEL), DOWN, 5.0),
)


def limit_use(q: np.ndarray, limits: pl.JointLimits, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(speed, acceleration) share of each joint's limit the path ``q`` uses at most, (6,) each."""
    v = np.abs(np.diff(q, axis=0)).max(axis=0) / dt / limits.speed
    a = np.abs(np.diff(q, n=2, axis=0)).max(axis=0) / dt**2 / limits.acceleration
    return v, a


def joints_of(case: Case, robot) -> np.ndarray:
    return pl.paths.to_joints(case.build(), robot.kinematics, q0=ex.Q0[case.orientation], limits=robot.limits)


def print_paths(robot) -> None:
    print(f"the suite: {len(SUITE)} paths, each within {MAX_USE:.0%} of every joint's speed and acceleration limit")
    print(f"  {'set':<10} {'path':<54} {'s':>5} {'kg':>4}  {'speed %':>7} {'(joint)':>7} {'accel %':>7} {'(joint)':>7}")
    for case in SUITE:
        try:
            q = joints_of(case, robot)
        except pl.LimitError as exc:
            print(f"  {case.group:<10} {case.name:<54} {exc}")
            continue
        v, a = limit_use(q, robot.limits, robot.dt)
        flag = "" if max(v.max(), a.max()) <= MAX_USE else "  OVER"
        print(
            f"  {case.group:<10} {case.name:<54} {q.shape[0] * robot.dt:5.1f} {case.payload:4.0f}  {100 * v.max():7.1f} {int(v.argmax()) + 1:>7} {100 * a.max():7.1f} {int(a.argmax()) + 1:>7}{flag}"
        )


# --------------------------------------------------------------------------- training and evaluation


@dataclass(frozen=True)
class Trained:
    """What the feedforward may be fitted from: the model, the one training path and its learning."""

    model: pl.JointModels
    excitation: pl.Run
    q: np.ndarray
    learned: pl.LearnResult


def train(seed: int, iterations: int) -> Trained:
    """The demo's pipeline on a 15 kg robot: identify at 16 ms, learn the training path."""
    robot = pl.sim.ManutecR3(seed=seed)
    run = robot.execute(pl.training_motion(robot, period=PERIOD, seed=seed))
    model = pl.identify(run.command, run.measured, dt=run.dt, period=PERIOD)
    q = ex.joint_path(robot, ex.TRAINING_PATH, 500)[1]
    return Trained(model, run, q, pl.learn_path(robot, q, model, iterations=iterations, progress=False))


def robot_for(case_index: int, seed: int, payload: float = TRAIN_PAYLOAD):
    """A fresh robot per path and method: every figure is the same whatever else runs."""
    return pl.sim.ManutecR3(seed=1000 * (seed + 1) + case_index, payload=payload)


def pose_mm(robot, q, u) -> float:
    """Mean Cartesian pose error (encoders) of commands ``u`` for path ``q``, mm."""
    return 1e3 * pl.metrics.path_errors(robot.kinematics, q, robot.execute(u).measured).pose_mean


def ff_pose_mm(robot, q, ff) -> float:
    u, _ = within_limits(q, ff.apply(q), robot.limits, robot.dt)
    return pose_mm(robot, q, u)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="5 learning iterations, the first half of each set")
    parser.add_argument("--seed", type=int, default=0, help="seed of the robot's noise and of the identification excitation")
    parser.add_argument("--only", default="paths,plant,r3,paper", help="comma-separated parts among paths, plant, r3, paper")
    args = parser.parse_args(argv)
    parts = set(args.only.split(","))
    t0 = time.perf_counter()
    robot = pl.sim.ManutecR3(seed=args.seed)
    if "paths" in parts:
        print_paths(robot)
    print(f"\n({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
