"""The simulated laser tracker and the time alignment on the simulated Manutec r3 (issue 12).

1. Interpolation: the tracker's true TCP between the 8 ms rows (a cubic spline through
   ``run.true`` in joint space, then the forward kinematics) against the simulator's own motion
   at 1 ms: Table 1's circle at 375 mm/s simulated again at a 1 ms command period with the
   commands interpolated linearly and delayed by 7 ms, which reproduces the 8 ms run's rows bit
   for bit (checked) and gives the motion between them. Also linear interpolation, for scale.
2. Alignment: a 1 kHz tracker with 15 um noise, its clock 0.3 s off and 200 ppm fast, 5 ms
   latency and 1 % dropouts (bursts of 20 ms on average), ``--seeds`` tracker seeds per path
   (the robot's runs are the same: the simulated r3 has no encoder noise by default). Per path:
   the clock error (the aligned controller time of each valid row's true tracker time, minus the
   row's time: rms and largest over the valid rows and the seeds), the drift error (mean +- std
   over the seeds), the rms of ``alignment.position - FK(run.true)`` over the valid rows
   (noise alone, averaged over the ~8 samples of a row: 15 / sqrt(8) = 5.3 um), the scatter the
   alignment reports (``residual_std``), the valid rows, and the wall time of ``measure`` and
   ``align`` (median over the seeds); then the clock and TCP errors when the drift is known
   (``align(..., drift=200e-6)``, as from a calibration: only the offset is fitted). Table 1's circle is the target of the issue (clock within
   ~20 us); the other paths of Table 2 show where the alignment falls short.

Run: ``PYTHONPATH=src python benchmarks/bench_tracker.py [--seeds 5] [--paths table1|all]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import pathlearn as pl
from pathlearn.reports import experiments

TRACKER = {"latency": 0.005, "clock_offset": 0.3, "clock_drift": 200e-6, "dropout": 0.01}
#: Short labels of Table 2's paths (experiments.TABLE2_PATHS).
SHORT = {
    experiments.TABLE1_PATH: "hor. circle, downside (Table 1)",
    "vert. circle, gripper downside": "vert. circle, downside",
    experiments.TRAINING_PATH: "hor. + vert. circles, upside (training)",
    "hor. circles, gripper upside, x = 100 ... 650 mm": "hor. circles along x, upside",
    "hor. rectangles, gripper upside, x = 125 ... 650 mm": "hor. rectangles along x, upside",
}
PATHS = {
    "table1": [(experiments.TABLE1_PATH, 375)],
    "all": [
        (experiments.TABLE1_PATH, 375),
        (experiments.TABLE1_PATH, 188),
        ("vert. circle, gripper downside", 375),
        (experiments.TRAINING_PATH, 500),
        (experiments.TRAINING_PATH, 250),
        ("hor. circles, gripper upside, x = 100 ... 650 mm", 375),
        ("hor. rectangles, gripper upside, x = 125 ... 650 mm", 375),
    ],
}


def interpolation() -> None:
    robot = pl.sim.ManutecR3()
    _, q = experiments.joint_path(robot, experiments.TABLE1_PATH, 375)
    run = robot.execute(q)
    t8 = run.time
    t1 = np.arange(8 * (run.n_samples - 1) + 1) * 0.001
    u1 = np.column_stack([np.interp(t1 - 0.007, t8, np.asarray(q)[:, j]) for j in range(6)])
    fine = pl.sim.ManutecR3(robot.parameters.replace(dt=0.001, acceleration_max=1e6, speed_max=100.0)).execute(u1)
    same = np.array_equal(fine.true[::8], run.true)
    truth = robot.kinematics.position(fine.true)
    m = pl.sim.LaserTracker(robot.kinematics, latency=0.0, noise_std=0.0).measure(run)
    cubic = np.linalg.norm(m.position - truth, axis=1)
    linear_q = np.column_stack([np.interp(t1, t8, run.true[:, j]) for j in range(6)])
    linear = np.linalg.norm(robot.kinematics.position(linear_q) - truth, axis=1)
    print(f"1. True TCP between the rows, Table 1's circle at 375 mm/s ({t1.size} samples at 1 ms; rows of the 1 ms run equal the 8 ms run's: {same})")
    for name, e in (("cubic spline in joint space (the tracker's)", cubic), ("linear in joint space", linear)):
        print(f"   {name:44s} rms {1e6 * np.sqrt(np.mean(e**2)):6.2f} um   max {1e6 * e.max():6.2f} um")


def alignment(seeds: int, paths) -> None:
    print(
        f"\n2. Alignment: tracker 1 kHz, 15 um, clock offset {TRACKER['clock_offset']} s, drift {TRACKER['clock_drift'] * 1e6:g} ppm, "
        f"latency {TRACKER['latency'] * 1e3:g} ms, dropout {TRACKER['dropout']:.0%}; {seeds} tracker seeds"
    )
    header = (
        f"   {'path':50s} {'clock rms':>9s} {'max':>7s} {'drift err':>14s} {'TCP rms':>8s} {'scatter':>8s} {'valid':>6s} "
        f"{'measure':>8s} {'align':>7s} {'drift known: clock rms':>22s} {'TCP rms':>8s}"
    )
    print(header)
    robot = pl.sim.ManutecR3(seed=0)
    kinematics = robot.kinematics
    for name, speed in paths:
        _, q = experiments.joint_path(robot, name, speed)
        run = robot.execute(q)
        truth = kinematics.position(run.true)
        clock, drift, tcp, scatter, valid, t_measure, t_align, clock_known, tcp_known = [], [], [], [], [], [], [], [], []
        for seed in range(seeds):
            tracker = pl.sim.LaserTracker(kinematics, seed=seed, **TRACKER)
            t0 = time.perf_counter()
            m = tracker.measure(run)
            t1 = time.perf_counter()
            a = pl.sensing.align(m, run, kinematics)
            t2 = time.perf_counter()
            error = (a.controller_time(tracker.tracker_time(run.time)) - run.time)[a.valid]
            clock.append(error)
            drift.append(a.drift - TRACKER["clock_drift"])
            tcp.append(a.position[a.valid] - truth[a.valid])
            scatter.append(a.residual_std)
            valid.append(a.n_valid / run.n_samples)
            t_measure.append(t1 - t0)
            t_align.append(t2 - t1)
            k = pl.sensing.align(m, run, kinematics, drift=TRACKER["clock_drift"])  # a drift known from a calibration
            clock_known.append((k.controller_time(tracker.tracker_time(run.time)) - run.time)[k.valid])
            tcp_known.append(k.position[k.valid] - truth[k.valid])
        c, e = np.concatenate(clock), np.concatenate(tcp)
        ck, ek = np.concatenate(clock_known), np.concatenate(tcp_known)
        label = f"{SHORT[name]} at {speed} mm/s, {run.n_samples} rows"
        print(
            f"   {label:58s} {1e6 * np.sqrt(np.mean(c**2)):6.1f} us {1e6 * np.abs(c).max():4.0f} us "
            f"{1e6 * np.mean(drift):+5.1f}+-{1e6 * np.std(drift):4.1f} ppm {1e6 * np.sqrt(np.mean(e**2)):5.2f} um {1e6 * np.mean(scatter):5.1f} um "
            f"{np.mean(valid):6.1%} {1e3 * np.median(t_measure):5.1f} ms {1e3 * np.median(t_align):4.0f} ms "
            f"{1e6 * np.sqrt(np.mean(ck**2)):19.1f} us {1e6 * np.sqrt(np.mean(ek**2)):5.2f} um"
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="tracker seeds per path (default 5)")
    parser.add_argument("--paths", choices=sorted(PATHS), default="all", help="Table 1's circle only, or Table 2's paths too (default all)")
    args = parser.parse_args(argv)
    pl.sim.ManutecR3().execute(np.tile(pl.sim.ManutecR3().home, (4, 1)))  # compile the kernel before timing
    interpolation()
    alignment(args.seeds, PATHS[args.paths])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
