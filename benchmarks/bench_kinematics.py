"""Cost and reliability of ``pl.kinematics``: forward, Jacobian and inverse of three arms, the
numerical inverse's success from perturbed starts, and a Cartesian path file turned into joints.

The arms:

- ``r3``: the simulated Manutec r3 (``pl.sim.ManutecR3().kinematics``), whose spherical-wrist DH
  layout gets the analytic inverse (``inverse_method == "analytic"``).
- ``r3 numerical``: the same arm through the numerical (Levenberg-Marquardt) inverse. The API
  picks the solver from the DH layout and has no switch, so this is the r3's table built with
  :func:`pl.kinematics.from_dh` with ``a4 = 1 um`` instead of 0: the wrist axes no longer meet,
  the layout is not the spherical wrist, the inverse is numerical, and the TCP moves by at most
  1 um (printed).
- ``UR5e``: Universal Robots' published classical DH table (:data:`UR5E_DH`, the one
  ``tests/kinematics/urdf_files.py`` uses), joint ranges of ur_description (+-2 pi, elbow +-pi);
  numerical inverse. Also built with :func:`pl.kinematics.from_urdf` from
  ``tests/kinematics/data/ur5e.urdf`` when that file is there (construction time only).

Timings: "1" is the mean wall time of a call with one pose, over ``--n`` different poses (Python
overhead and validation included); "batch" is one call with all of them, given per pose. The
inverse's starts: the analytic one gets each pose's own branch and ``q_ref`` (its batch, poses of
branch (1, 1, 1) only: one call has one branch); the numerical one ``q_ref`` = the sampled joints
perturbed by 0.1 rad per joint (of the poses it solves from there). "search 1" is the numerical
inverse without ``q_ref`` (its 36 starts, ``pathlearn.kinematics.serial.IK_STARTS``), over 50
poses. Best of ``--repeats``.

Success of the numerical inverse: joints drawn uniformly inside the ranges, their TCP pose by
``forward``, then ``inverse`` of each pose on its own, starting from the sampled joints plus a
uniform perturbation in [-delta, delta] rad per joint (clipped into the ranges). "same q": the
solution is the sampled configuration (to 1e-6 rad, modulo 2 pi); "other": another solution of
the pose. Failures are ``LimitError`` (counted by their message: no convergence, or a solution
outside the joint ranges); one message of each kind is printed. Residuals are of the solutions
returned, by ``forward``: position error norm and rotation angle between target and reached.
Steps are the solver's pose evaluations per sample (trial steps included; it gives up once past
``IK_MAX_ITERATIONS``): the public API does not report them, so they are read from the compiled
kernel the inverse calls (``pathlearn.kinematics.serial._ik_kernel``, private: if its signature
changes, this column says "n/a").

The path row: a horizontal circle of 0.15 m at 375 mm/s around each arm's home TCP, 3.5 s at
8 ms (438 samples), written to a CSV file (``time, x, y, z, qw, qx, qy, qz``) and read back with
``pl.io.read_path(..., kinematics=..., q0=home)``; also the same read without kinematics, and
``pl.paths.to_joints`` alone on the path in memory.

Prints figures, asserts nothing. Run:
``PYTHONPATH=src python benchmarks/bench_kinematics.py [--n 1000] [--trials 1000] [--repeats 5] [--seed 0]``
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

import pathlearn as pl
from pathlearn.errors import LimitError
from pathlearn.kinematics import serial

#: The kinematics tests' folder: the UR5e's published DH table (urdf_files.UR5E_DH, cited
#: there) and the URDF written from it.
TESTS = Path(__file__).resolve().parent.parent / "tests" / "kinematics"
sys.path.insert(0, str(TESTS))
from urdf_files import UR5E_DH, UR5E_LIMITS  # noqa: E402

#: A UR5e configuration with the tool pointing down in front of the base (the path's centre).
UR5E_HOME = np.array([0.0, -1.9, 1.9, -1.571, -1.571, 0.0])
#: m: the r3's a4 in the numerical variant (0 in the real table).
A4_OFFSET = 1e-6
URDF = TESTS / "data" / "ur5e.urdf"
DELTAS = (0.1, 0.5, 1.0)
PATH_SECONDS, PATH_DT, RADIUS, SPEED = 3.5, 0.008, 0.15, 0.375


def _arms() -> dict[str, tuple[pl.kinematics.Kinematics, np.ndarray]]:
    """name -> (kinematics, home)."""
    robot = pl.sim.ManutecR3()
    r3 = robot.kinematics
    table = np.column_stack([r3.a, r3.alpha, r3.d, r3.theta_offset])
    table[3, 0] = A4_OFFSET
    r3_numerical = pl.kinematics.from_dh(table, tool_offset=r3.tool_offset, position_min=r3.position_min, position_max=r3.position_max)
    ur5e = pl.kinematics.from_dh(UR5E_DH, position_min=-UR5E_LIMITS, position_max=UR5E_LIMITS)
    return {"r3": (r3, robot.home), "r3 numerical": (r3_numerical, robot.home), "UR5e": (ur5e, UR5E_HOME)}


def _best(run, repeats: int) -> float:
    """s, the best wall time of ``repeats`` calls of ``run()`` (after one warm-up call)."""
    run()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


def _sample(kin, n: int, rng) -> np.ndarray:
    """(n, 6) rad, uniform inside the joint ranges."""
    return rng.uniform(kin.position_min, kin.position_max, size=(n, 6))


def _perturbed(kin, q: np.ndarray, delta: float, rng) -> np.ndarray:
    return np.clip(q + rng.uniform(-delta, delta, size=q.shape), kin.position_min, kin.position_max)


def _residuals(kin, q: np.ndarray, p: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n,) m and (n,) rad: position error norm and rotation angle of ``q``'s TCP against ``p``, ``R``."""
    p2, R2 = kin.forward(q)
    M = np.einsum("nji,njk->nik", R, R2)  # the rotation from target to reached
    s = np.linalg.norm(np.stack([M[:, 2, 1] - M[:, 1, 2], M[:, 0, 2] - M[:, 2, 0], M[:, 1, 0] - M[:, 0, 1]], axis=1), axis=1) / 2
    c = (np.trace(M, axis1=1, axis2=2) - 1.0) / 2
    return np.linalg.norm(p2 - p, axis=1), np.arctan2(s, c)  # atan2: accurate for small angles too


def _steps(kin, p: np.ndarray, R: np.ndarray, start: np.ndarray) -> np.ndarray | None:
    """(n,) pose evaluations of the numerical solver for each pose from its start (private kernel)."""
    args = (kin.theta_offset, kin.d, kin.a, kin.alpha, kin.base, kin.tool_offset, kin.tool_rotation)
    steps = np.empty(p.shape[0])
    q, residual = np.empty((1, 6)), np.empty((1, 3))
    try:
        for k in range(p.shape[0]):
            serial._ik_kernel(
                *args, p[k : k + 1].copy(), R[k : k + 1].copy(), start[k : k + 1].copy(), False, *serial.IK_TOLERANCE, serial.IK_MAX_ITERATIONS, q, residual
            )
            steps[k] = residual[0, 2]
    except Exception:  # the private kernel changed: no figure rather than a wrong one
        return None
    return steps


def _wrapped_equal(a: np.ndarray, b: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    d = np.remainder(a - b + np.pi, 2 * np.pi) - np.pi
    return np.all(np.abs(d) <= tol, axis=1)


def _timed_poses(kin, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """``n`` configurations (n, 6) and the starts (n, 6) the timed inverse calls get: analytic, the
    configurations themselves (all on branch (1, 1, 1), the batch call's one branch); numerical,
    perturbed by 0.1 rad per joint, of the poses solved from there."""
    q = _sample(kin, 4 * n, rng)
    if kin.inverse_method == "analytic":
        q = q[np.all(kin.branch(q) == 1.0, axis=1)][:n]
        return q, q
    starts = _perturbed(kin, q, 0.1, rng)
    p, R = kin.forward(q)
    ok = np.zeros(len(q), dtype=bool)
    for k in range(len(q)):
        try:
            kin.inverse(p[k : k + 1], R[k : k + 1], q_ref=starts[k : k + 1])
            ok[k] = True
        except LimitError:
            pass
        if ok.sum() == n:
            break
    return q[ok][:n], starts[ok][:n]


def _timing_row(name: str, kin, n: int, repeats: int, rng) -> str:
    q, starts = _timed_poses(kin, n, rng)
    p, R = kin.forward(q)
    branches = kin.branch(q)
    m = len(q)

    def forward_each():
        for k in range(m):
            kin.forward(q[k])

    def jacobian_each():
        for k in range(m):
            kin.jacobian(q[k])

    def inverse_each():
        for k in range(m):
            kin.inverse(p[k : k + 1], R[k : k + 1], branch=branches[k], q_ref=starts[k : k + 1])

    few = min(m, 50)

    def search():  # the numerical inverse without q_ref: IK_STARTS
        for k in range(few):
            try:
                kin.inverse(p[k : k + 1], R[k : k + 1])
            except LimitError:
                pass

    figures = [
        _best(forward_each, repeats) / m,
        _best(lambda: kin.forward(q), repeats) / m,
        _best(jacobian_each, repeats) / m,
        _best(lambda: kin.jacobian(q), repeats) / m,
        _best(inverse_each, repeats) / m,
        _best(lambda: kin.inverse(p, R, q_ref=starts), repeats) / m,
    ]
    t_search = f"{_best(search, 1) / few * 1e6:10.0f}" if kin.inverse_method == "numerical" else f"{'-':>10}"
    us = [f * 1e6 for f in figures]
    return f"{name:<14}{kin.inverse_method:<11}{m:6d}{us[0]:10.1f}{us[1]:8.2f}{us[2]:11.1f}{us[3]:8.2f}{us[4]:10.1f}{us[5]:8.2f}{t_search}"


def timings(arms, n: int, repeats: int, rng) -> None:
    print(f"Per-call wall time (us): '1' = mean of calls with one pose each; 'batch' = one call with all n poses, per pose; best of {repeats}")
    head = f"{'arm':<14}{'inverse':<11}{'n':>6}{'forward 1':>10}{'batch':>8}{'jacobian 1':>11}{'batch':>8}{'inverse 1':>10}{'batch':>8}{'search 1':>10}"
    print(head)
    print("-" * len(head))
    for name, (kin, _) in arms.items():
        print(_timing_row(name, kin, n, repeats, rng))
    print("(inverse: analytic from each pose's branch and q_ref; numerical from q_ref = the joints + 0.1 rad; search: no q_ref, 50 poses)")


def success(arms, trials: int, rng) -> None:
    print()
    print(f"Numerical inverse from perturbed starts: {trials} random reachable poses per arm and delta, each solved on its own")
    head = (
        f"{'arm':<14}{'delta rad':>9}{'solved':>8}{'same q':>8}{'other':>7}{'no conv':>8}{'range':>7}"
        f"{'steps med':>10}{'max':>5}{'pos res med':>12}{'max m':>9}{'rot res med':>12}{'max rad':>9}{'us/pose':>9}"
    )
    print(head)
    print("-" * len(head))
    examples: dict[str, str] = {}
    for name, (kin, _) in arms.items():
        if kin.inverse_method != "numerical":
            continue
        q = _sample(kin, trials, rng)
        p, R = kin.forward(q)
        for delta in DELTAS:
            starts = _perturbed(kin, q, delta, rng)
            solved = np.full((trials, 6), np.nan)
            failure = np.array([""] * trials, dtype=object)
            t0 = time.perf_counter()
            for k in range(trials):
                try:
                    solved[k] = kin.inverse(p[k : k + 1], R[k : k + 1], q_ref=starts[k : k + 1])[0]
                except LimitError as exc:
                    kind = "no conv" if "did not converge" in str(exc) else "range" if "range limit" in str(exc) else "other error"
                    failure[k] = kind
                    examples.setdefault(kind, f"{name}, delta {delta:g}: {exc}")
            per_pose = (time.perf_counter() - t0) / trials
            ok = failure == ""
            same = ok & _wrapped_equal(np.nan_to_num(solved), q)
            if not ok.any():
                print(f"{name:<14}{delta:9.1f}  no pose solved")
                continue
            pos, rot = _residuals(kin, solved[ok], p[ok], R[ok])
            steps = _steps(kin, p[ok], R[ok], starts[ok])
            step_cols = f"{np.median(steps):10.0f}{steps.max():5.0f}" if steps is not None and steps.size else f"{'n/a':>10}{'n/a':>5}"
            print(
                f"{name:<14}{delta:9.1f}{ok.mean():8.1%}{same.mean():8.1%}{(ok & ~same).mean():7.1%}{(failure == 'no conv').mean():8.1%}"
                f"{(failure == 'range').mean():7.1%}{step_cols}{np.median(pos):12.1e}{pos.max():9.1e}{np.median(rot):12.1e}{rot.max():9.1e}{per_pose * 1e6:9.0f}"
            )
    print(
        f"(steps: pose evaluations per solved pose, the solver gives up past {serial.IK_MAX_ITERATIONS}; solver tolerance {serial.IK_TOLERANCE[0]:g} m, {serial.IK_TOLERANCE[1]:g} rad per component)"
    )
    print("How a failure is reported (pathlearn.LimitError, first of each kind):")
    for kind, message in examples.items():
        print(f"  [{kind}] {message}")


def _circle(kin, home) -> pl.paths.Path:
    """3.5 s at 8 ms: a horizontal circle around the TCP at ``home``, its orientation kept."""
    p, R = kin.forward(home)
    ramps = 2 * SPEED / 2.0  # the rest-to-rest ramps at accel 2 m/s²
    settle = PATH_SECONDS - 2 * np.pi * RADIUS / SPEED - ramps / 2
    path = pl.paths.circle(center=(p[0], p[1] + RADIUS, p[2]), radius=RADIUS, speed=SPEED, orientation=R, dt=PATH_DT, settle=settle)
    n = int(round(PATH_SECONDS / PATH_DT))
    return pl.paths.Path(dt=PATH_DT, position=path.position[:n], rotation=path.rotation[:n], name="circle")


def _write_csv(file: Path, path: pl.paths.Path) -> None:
    quat = Rotation.from_matrix(path.rotation).as_quat()[:, [3, 0, 1, 2]]  # w, x, y, z
    data = np.column_stack([np.arange(path.n_samples) * path.dt, path.position, quat])
    np.savetxt(file, data, delimiter=",", header="time,x,y,z,qw,qx,qy,qz", comments="", fmt="%.17g")


def paths(arms, repeats: int) -> None:
    print()
    print(
        f"A {PATH_SECONDS:g} s Cartesian path at {PATH_DT * 1e3:g} ms (circle r = {RADIUS * 1e3:.0f} mm at {SPEED * 1e3:.0f} mm/s around home) to joints, best of {repeats} (ms)"
    )
    head = f"{'arm':<14}{'inverse':<11}{'samples':>8}{'read_path + kinematics':>24}{'read_path alone':>17}{'to_joints alone':>17}"
    print(head)
    print("-" * len(head))
    with tempfile.TemporaryDirectory() as folder:
        for name, (kin, home) in arms.items():
            print(_path_row(name, kin, home, Path(folder), repeats))


def _path_row(name: str, kin, home, folder: Path, repeats: int) -> str:
    path = _circle(kin, home)
    file = folder / f"{name.replace(' ', '_')}.csv"
    _write_csv(file, path)
    try:
        with_kin = _best(lambda: pl.io.read_path(file, dt=PATH_DT, kinematics=kin, q0=home), repeats)
    except LimitError as exc:
        return f"{name:<14}{kin.inverse_method:<11}{path.n_samples:8d}  failed: {exc}"
    alone = _best(lambda: pl.io.read_path(file, dt=PATH_DT), repeats)
    to_joints = _best(lambda: pl.paths.to_joints(path, kin, q0=home), repeats)
    return f"{name:<14}{kin.inverse_method:<11}{path.n_samples:8d}{with_kin * 1e3:24.2f}{alone * 1e3:17.2f}{to_joints * 1e3:17.2f}"


def construction(arms, repeats: int) -> None:
    print()
    r3, r3_numerical = arms["r3"][0], arms["r3 numerical"][0]
    q = _sample(r3, 1000, np.random.default_rng(1))
    moved = np.linalg.norm(r3.position(q) - r3_numerical.position(q), axis=1).max()
    print(f"r3 numerical against r3: TCP at most {moved * 1e6:.3f} um apart over 1000 random configurations (a4 = {A4_OFFSET * 1e6:g} um)")
    t_dh = _best(lambda: pl.kinematics.from_dh(UR5E_DH, position_min=-UR5E_LIMITS, position_max=UR5E_LIMITS), repeats)
    line = f"construction: from_dh(UR5e table) {t_dh * 1e6:.0f} us"
    if URDF.is_file():
        t_urdf = _best(lambda: pl.kinematics.from_urdf(URDF), repeats)
        ur5e = pl.kinematics.from_urdf(URDF)
        agree = np.abs(ur5e.position(q[:100] * 0.5) - arms["UR5e"][0].position(q[:100] * 0.5)).max()
        line += f", from_urdf({URDF.name}) {t_urdf * 1e3:.2f} ms (its TCP within {agree:.1e} m of from_dh's, {ur5e.inverse_method} inverse)"
    print(line)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000, help="poses of the timed calls (default 1000)")
    parser.add_argument("--trials", type=int, default=1000, help="random poses per arm and perturbation for the success rate (default 1000)")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats, the best kept (default 5)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    arms = _arms()
    construction(arms, args.repeats)
    print()
    timings(arms, args.n, args.repeats, rng)
    success(arms, args.trials, rng)
    paths(arms, args.repeats)


if __name__ == "__main__":
    main()
