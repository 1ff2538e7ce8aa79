"""The suite of paths a feedforward trained on ONE path is judged on (beyond the paper).

Eighteen paths on the simulated Manutec r3, none of them the training path, each planned within
:data:`MAX_USE` of every joint's speed and acceleration limit (:func:`limit_use` says how much it
uses):

- the TEST set: the figures a feedforward is judged on (shapes, speeds 100-600 mm/s, workspace
  regions, a moving wrist, payloads of 5 and 25 kg on a robot trained with :data:`TRAIN_PAYLOAD`);
- the VALIDATION set: other paths, the only ones any choice of the feedforward's settings looked
  at (round 2 appended a slow circle, a slow line and a circle with a tilting tool).

Each path runs on a robot of its own (:func:`robot_for`, seeded by its place in :data:`SUITE`),
so that its figures do not depend on what else ran. ``pathlearn demo`` runs the test set in its
"Beyond the paper" section; ``benchmarks/bench_generalization.py`` runs both sets, learning on
each path and the ablation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import paths
from ..interfaces import JointLimits
from ..sim import ManutecR3
from . import experiments as ex

__all__ = ["ACCEL", "Case", "MAX_USE", "SUITE", "TRAIN_PAYLOAD", "joints_of", "limit_use", "robot_for"]

#: Share of every joint's speed and acceleration limit the suite's paths may use.
MAX_USE = 0.40
#: kg, the payload the feedforward is trained with (the simulator's default).
TRAIN_PAYLOAD = 15.0
#: m/s², tangential acceleration of the speed profiles.
ACCEL = 1.5


def _param(curve: Callable[[np.ndarray], np.ndarray], speed: float, *, orientation, settle=0.5, accel=ACCEL, dt=0.008, name="", tilt=None) -> paths.Path:
    """A path along ``curve(u)`` (u in [0, 1] -> (n, 3) m) at ``speed`` m/s with the rest-to-rest
    cycloidal profile over its arc length; ``tilt(u)`` -> (n, 3, 3) optionally turns the tool."""
    u = np.linspace(0.0, 1.0, 20001)
    p = curve(u)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    prof = paths.cycloidal_profile(s[-1], speed, accel, dt)
    prof = np.concatenate([prof, np.full(int(round(settle / dt)), prof[-1])])
    uk = np.interp(prof, s, u)
    R0 = paths.orientation_matrix(orientation)
    rot = R0 if tilt is None else tilt(uk) @ R0
    return paths.sampled(curve(uk), dt=dt, orientation=rot if tilt is not None else orientation, name=name)


def _rot_x(a: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotations about x by the angles ``a`` (n,) rad."""
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((a.size, 3, 3))
    out[:, 0, 0] = 1.0
    out[:, 1, 1], out[:, 1, 2], out[:, 2, 1], out[:, 2, 2] = c, -s, s, c
    return out


def _lissajous(centre, a, b, fa, fb, plane, speed, orientation, name) -> paths.Path:
    c = np.asarray(centre, float)
    e1, e2 = (np.array(v) for v in paths.PLANES[plane])

    def curve(u):
        th = 2 * np.pi * u
        return c + a * np.sin(fa * th)[:, None] * e1 + b * np.sin(fb * th)[:, None] * e2

    return _param(curve, speed, orientation=orientation, name=name)


def _spiral(centre, r0, r1, turns, rise, speed, orientation, name) -> paths.Path:
    c = np.asarray(centre, float)

    def curve(u):
        th = 2 * np.pi * turns * u
        r = r0 + (r1 - r0) * u
        return c + np.stack([r * np.cos(th), r * np.sin(th), rise * u], axis=1)

    return _param(curve, speed, orientation=orientation, name=name)


def _zigzag(start, step, across, n, speed, orientation, name, accel=ACCEL) -> paths.Path:
    """``n`` straight moves, each rest-to-rest (the joints reverse at every vertex)."""
    p = np.asarray(start, float)
    step, across = np.asarray(step, float), np.asarray(across, float)
    pieces = []
    for i in range(n):
        q = p + step + (across if i % 2 == 0 else -across)
        pieces.append(paths.line(p, q, speed, orientation=orientation, accel=accel, settle=0.0 if i < n - 1 else 0.5))
        p = q
    return paths.concatenate(*pieces, name=name)


def _tilting_line(start, end, angle, speed, name) -> paths.Path:
    a, b = np.asarray(start, float), np.asarray(end, float)
    return _param(lambda u: a + u[:, None] * (b - a), speed, orientation="downside", name=name, tilt=lambda u: _rot_x(angle * np.sin(2 * np.pi * u)))


def _tilting_circle(centre, radius, angle, speed, name) -> paths.Path:
    c = np.asarray(centre, float)

    def curve(u):
        th = 2 * np.pi * u
        return c + radius * np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], axis=1)

    return _param(curve, speed, orientation="downside", name=name, tilt=lambda u: _rot_x(angle * np.sin(2 * np.pi * u)))


@dataclass(frozen=True)
class Case:
    """One path of the suite.

    Attributes
    ----------
    shape : str, what the path is and where (without its speed and payload)
    group : str, ``"test"`` or ``"validation"``
    speed_mm_s : int, mm/s, the path's speed
    build : callable, speed (m/s) -> :class:`pathlearn.paths.Path`
    orientation : str, the branch of the inverse kinematics (:data:`pathlearn.reports.experiments.Q0`)
    payload : float kg, of the robot that runs it
    """

    shape: str
    group: str
    speed_mm_s: int
    build: Callable[[float], paths.Path]
    orientation: str
    payload: float = TRAIN_PAYLOAD

    @property
    def name(self) -> str:
        """The shape, the speed and a payload other than :data:`TRAIN_PAYLOAD`."""
        kg = "" if self.payload == TRAIN_PAYLOAD else f", {self.payload:g} kg"
        return f"{self.shape}, {self.speed_mm_s} mm/s{kg}"

    def path(self) -> paths.Path:
        """The TCP path at :attr:`speed_mm_s`."""
        return self.build(self.speed_mm_s / 1000)


DOWN, UP = "downside", "upside"
#: The suite, test set first; a path's place is its robot's seed (:func:`robot_for`): append only.
SUITE = (
    # ---- test set
    Case(
        "vertical circle (xz) r 150 mm, front",
        "test",
        300,
        lambda v: paths.circle((1.0, 0.0, 0.9), 0.15, v, plane="xz", orientation=DOWN, accel=ACCEL),
        DOWN,
    ),
    Case(
        "rectangle 300x200 mm blended, left",
        "test",
        300,
        lambda v: paths.rectangle((0.6, 0.5, 0.9), 0.3, 0.2, v, corner_radius=0.05, orientation=DOWN, accel=ACCEL),
        DOWN,
    ),
    Case("zigzag, 5 stops, low", "test", 250, lambda v: _zigzag((0.8, -0.3, 0.55), (0.0, 0.15, 0.0), (0.12, 0.0, 0.0), 4, v, DOWN, "zigzag"), DOWN),
    Case("figure-eight (yz), upside, high", "test", 350, lambda v: _lissajous((1.0, 0.0, 1.7), 0.2, 0.1, 1, 2, "yz", v, UP, "figure-eight"), UP),
    Case("spiral r 50-200 mm, 2 turns, right", "test", 200, lambda v: _spiral((0.75, -0.45, 0.75), 0.05, 0.2, 2, 0.1, v, DOWN, "spiral"), DOWN),
    Case("vertical circle (yz) r 150 mm", "test", 600, lambda v: paths.circle((0.9, 0.0, 1.0), 0.15, v, plane="yz", orientation=DOWN, accel=ACCEL), DOWN),
    Case("long line across", "test", 100, lambda v: paths.line((0.7, -0.6, 0.9), (0.8, 0.5, 1.2), v, orientation=DOWN, accel=ACCEL), DOWN),
    Case(
        "line, tool tilting +-20 deg (wrist moves)",
        "test",
        200,
        lambda v: _tilting_line((0.9, -0.3, 0.9), (0.9, 0.3, 1.0), np.radians(20), v, "tilt"),
        DOWN,
    ),
    Case(
        "rectangle (xz) 250x200 mm, upside",
        "test",
        300,
        lambda v: paths.rectangle((1.0, 0.2, 1.7), 0.25, 0.2, v, plane="xz", corner_radius=0.05, orientation=UP, accel=ACCEL),
        UP,
        5.0,
    ),
    Case(
        "vertical circle (yz) r 120 mm",
        "test",
        450,
        lambda v: paths.circle((0.9, 0.4, 1.1), 0.12, v, plane="yz", orientation=DOWN, accel=ACCEL),
        DOWN,
        25.0,
    ),
    # ---- validation set
    Case("V circle r 200 mm", "validation", 300, lambda v: paths.circle((0.9, -0.2, 1.1), 0.2, v, orientation=DOWN, accel=ACCEL), DOWN),
    Case("V figure-eight (xz)", "validation", 250, lambda v: _lissajous((0.8, 0.2, 1.0), 0.2, 0.12, 1, 2, "xz", v, DOWN, "figure-eight xz"), DOWN),
    Case(
        "V zigzag (xz)",
        "validation",
        250,
        lambda v: _zigzag((1.1, 0.1, 0.7), (0.0, 0.0, 0.12), (-0.15, 0.0, 0.0), 4, v, DOWN, "zigzag xz", accel=1.2),
        DOWN,
    ),
    Case(
        "V rectangle (yz) 300x200 mm",
        "validation",
        380,
        lambda v: paths.rectangle((1.1, -0.1, 1.0), 0.3, 0.2, v, plane="yz", corner_radius=0.05, orientation=DOWN, accel=ACCEL),
        DOWN,
    ),
    Case("V circle r 150 mm", "validation", 350, lambda v: paths.circle((1.0, -0.3, 0.9), 0.15, v, orientation=DOWN, accel=ACCEL), DOWN, 5.0),
    # round 2: what round 1's validation set lacked (a slow path, a moving wrist); appended, so
    # that every earlier path keeps its robot seed
    Case("V slow circle r 120 mm", "validation", 120, lambda v: paths.circle((0.8, 0.35, 1.2), 0.12, v, orientation=DOWN, accel=ACCEL), DOWN),
    Case("V slow line", "validation", 80, lambda v: paths.line((1.0, 0.4, 0.7), (0.6, -0.2, 1.0), v, orientation=DOWN, accel=ACCEL), DOWN),
    Case(
        "V circle r 100 mm, tool tilting +-15 deg (wrist)",
        "validation",
        200,
        lambda v: _tilting_circle((0.85, 0.3, 1.0), 0.1, np.radians(15), v, "tilting circle"),
        DOWN,
    ),
)


def limit_use(q: np.ndarray, limits: JointLimits, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(speed, acceleration) share of each joint's limit the path ``q`` (N, 6) rad at ``dt`` s uses at most, (6,) each."""
    v = np.abs(np.diff(q, axis=0)).max(axis=0) / dt / limits.speed
    a = np.abs(np.diff(q, n=2, axis=0)).max(axis=0) / dt**2 / limits.acceleration
    return v, a


def joints_of(case: Case, robot) -> np.ndarray:
    """(N, 6) rad at ``robot.dt``: the joint angles of ``case``'s path on ``case.orientation``'s branch."""
    return paths.to_joints(case.path(), robot.kinematics, q0=ex.Q0[case.orientation], limits=robot.limits)


def robot_for(case_index: int, seed: int, payload: float = TRAIN_PAYLOAD) -> ManutecR3:
    """A fresh robot per path and method: every figure is the same whatever else runs.

    ``case_index`` is the path's place in :data:`SUITE`, ``seed`` the run's seed (the demo's
    ``--seed``), ``payload`` kg.
    """
    return ManutecR3(seed=1000 * (seed + 1) + case_index, payload=payload)
