"""Time and peak memory of the main calls on long paths (1e4, 1e5, 1e6 samples): prints, asserts nothing.

    PYTHONPATH=src python benchmarks/bench_scale.py [--max-samples 100000] [--only to_joints,path_errors]

The path is a horizontal circle of 0.15 m at 375 mm/s, as many turns as fill N samples at the
robot's period (8 ms). The calls, through the public API as in README.md: ``to_joints``,
``robot.execute`` (``pl.sim.ManutecR3``), ``pl.identify`` (order selection, on a training motion
of N samples), ``path_errors``, ``learn_path`` (one iteration: two executions), ``Feedforward.fit``
and ``Feedforward.apply``.

Each measurement runs in a fresh Python process: it loads its inputs (written once per N by this
process), warms the compiled kernels up on a short input, resets its peak-RSS mark
(``/proc/self/clear_refs``, Linux), makes the call and reports its wall time and the peak resident
memory above what the process held just before the call (inputs, interpreter, compiled code).
Calls under 0.5 s are repeated up to five times and the best time is kept. The exponent is the
least-squares slope of log time against log N.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import pathlearn as pl

SIZES = (10_000, 100_000, 1_000_000)
CALLS = ("to_joints", "execute", "identify", "path_errors", "learn_path", "fit", "apply")
RADIUS, SPEED, ACCEL, SETTLE = 0.15, 0.375, 2.0, 0.5


def _circle(robot, n_samples: int) -> pl.paths.Path:
    """A circle of about ``n_samples`` samples at ``robot.dt`` (the rest-to-rest ramps last 2 v / a)."""
    length = (n_samples * robot.dt - SETTLE - 2 * SPEED / ACCEL) * SPEED
    x, y, z = robot.kinematics.position(robot.home)
    return pl.paths.circle(center=(x, y + RADIUS, z), radius=RADIUS, speed=SPEED, accel=ACCEL, turns=length / (2 * np.pi * RADIUS), dt=robot.dt, settle=SETTLE)


def _prepare(folder: Path, n_samples: int, calls) -> None:
    """Write the inputs of the calls at ``n_samples`` into ``folder``."""
    robot = pl.sim.ManutecR3(seed=0)
    q_des = pl.paths.to_joints(_circle(robot, n_samples), robot.kinematics, q0=robot.home)
    np.save(folder / "q_des.npy", q_des)
    np.save(folder / "measured.npy", robot.execute(q_des).measured)
    if "identify" in calls:
        run = robot.execute(pl.training_motion(robot, n_samples=q_des.shape[0]))
        np.save(folder / "train_command.npy", run.command)
        np.save(folder / "train_measured.npy", run.measured)
    run = robot.execute(pl.training_motion(robot, period=0.016))
    pl.identify(run.command, run.measured, dt=run.dt, period=0.016).save(folder / "model.npz")


def _status_kb(field: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    raise RuntimeError(f"/proc/self/status has no {field}")


def _setup(call: str, folder: Path):
    """(warm-up, measured call) for ``call``, inputs loaded from ``folder``."""
    robot = pl.sim.ManutecR3(seed=0)
    kin = robot.kinematics
    q = np.load(folder / "q_des.npy")
    measured = np.load(folder / "measured.npy")
    model = pl.JointModels.load(folder / "model.npz")
    u = 2 * q - measured  # a first-order correction: learned-like commands for the filter fit
    if call == "to_joints":
        path, short = _circle(robot, q.shape[0]), _circle(robot, 2000)
        return (lambda: pl.paths.to_joints(short, kin, q0=robot.home)), (lambda: pl.paths.to_joints(path, kin, q0=robot.home))
    if call == "execute":
        return (lambda: robot.execute(q[:3])), (lambda: robot.execute(q))
    if call == "identify":
        cmd, meas = np.load(folder / "train_command.npy"), np.load(folder / "train_measured.npy")
        short = robot.execute(pl.training_motion(robot))
        return (lambda: pl.identify(short.command, short.measured, dt=robot.dt)), (lambda: pl.identify(cmd, meas, dt=robot.dt))
    if call == "path_errors":
        return (lambda: pl.metrics.path_errors(kin, q[:200], measured[:200])), (lambda: pl.metrics.path_errors(kin, q, measured))
    if call == "learn_path":
        return (
            lambda: pl.learn_path(robot, q[:500], model, iterations=1, progress=False),
            lambda: pl.learn_path(robot, q, model, iterations=1, progress=False),
        )
    if call == "fit":
        return (lambda: pl.Feedforward(n_w=7).fit(q[:2000], u[:2000], model=model)), (lambda: pl.Feedforward(n_w=7).fit(q, u, model=model))
    if call == "apply":
        ff = pl.Feedforward(n_w=7).fit(q[:10_000], u[:10_000], model=model)
        return (lambda: ff.apply(q[:200])), (lambda: ff.apply(q))
    raise ValueError(f"call: expected one of {CALLS}, got {call!r}")


def _child(call: str, folder: Path) -> None:
    """Measure one call in this (fresh) process; print a JSON line."""
    warm_up, run = _setup(call, folder)
    warm_up()
    Path("/proc/self/clear_refs").write_text("5")  # peak RSS := current RSS
    before = _status_kb("VmRSS")
    start = time.perf_counter()
    run()
    times = [time.perf_counter() - start]
    peak = _status_kb("VmHWM") - before
    while times[0] < 0.5 and len(times) < 5:
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    print(json.dumps({"time": min(times), "peak_mb": peak / 1024}))


def _measure(call: str, folder: Path) -> dict:
    out = subprocess.run([sys.executable, __file__, "--child", call, str(folder)], capture_output=True, text=True)
    if out.returncode != 0:
        return {"error": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else f"exit {out.returncode}"}
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-samples", type=int, default=SIZES[-1], help="largest N measured (default 1e6)")
    parser.add_argument("--only", default=",".join(CALLS), help=f"comma-separated calls among {','.join(CALLS)}")
    parser.add_argument("--child", nargs=2, metavar=("CALL", "FOLDER"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _child(args.child[0], Path(args.child[1]))
        return
    calls = [c for c in args.only.split(",") if c]
    for c in calls:
        if c not in CALLS:
            parser.error(f"--only: expected calls among {','.join(CALLS)}, got {c!r}")
    sizes = [n for n in SIZES if n <= args.max_samples]
    results = {c: {} for c in calls}
    actual = {}
    for n in sizes:
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            t0 = time.perf_counter()
            _prepare(folder, n, calls)
            actual[n] = np.load(folder / "q_des.npy", mmap_mode="r").shape[0]
            print(f"N = {actual[n]}: inputs prepared in {time.perf_counter() - t0:.1f} s", flush=True)
            for c in calls:
                results[c][n] = r = _measure(c, folder)
                print(f"  {c:<12} " + (f"{r['time']:8.3f} s {r['peak_mb']:9.1f} MB" if "time" in r else r["error"]), flush=True)

    def cell(r, key, fmt):
        return format(r[key], fmt) if key in r else "failed"

    head = "".join(f"{f'N={n:.0e}':>10}" for n in sizes)
    print(f"\n{'call':<12}{'time [s]':>{10 * len(sizes)}}  exponent{'peak memory above inputs [MB]':>{10 * len(sizes) + 2}}")
    print(f"{'':<12}{head}  {'':>8}{head}")
    for c in calls:
        ok = [n for n in sizes if "time" in results[c][n]]
        slope = np.polyfit(np.log([actual[n] for n in ok]), np.log([results[c][n]["time"] for n in ok]), 1)[0] if len(ok) > 1 else np.nan
        times = "".join(f"{cell(results[c][n], 'time', '.3f'):>10}" for n in sizes)
        peaks = "".join(f"{cell(results[c][n], 'peak_mb', '.1f'):>10}" for n in sizes)
        print(f"{c:<12}{times}  {slope:8.2f}{peaks}")


if __name__ == "__main__":
    main()
