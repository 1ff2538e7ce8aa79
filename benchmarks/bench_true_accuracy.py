"""True accuracy from a laser tracker (issue 12): prints, asserts nothing.

    PYTHONPATH=src python benchmarks/bench_true_accuracy.py [--seeds 0-4] [--iterations 20]

For each seed, on the simulated r3 (15 kg) as ``pathlearn demo`` (its stage functions): the
model is identified at 16 ms; Table 1's circle and the training path (Table 2's first path at
500 mm/s) are learned from a simulated laser tracker (``pl.sim.LaserTracker``); ours with its
static term (``Feedforward(**demo.OURS)``, ``static="auto"``) is fitted to the
tracker-learned training path, with the same tracker's static calibration as its static term's
prior (``demo.CALIBRATION_POSES`` rests, ``pl.sensing.static_deflection``); the tracker is removed
and Table 2's ten rows run with it. Two
trackers: the demo's (1 kHz, 15 um, 2 ms latency, clock 0.37 s ahead and 50 ppm fast) and a hard
one (5 ms latency, 1 % dropouts in bursts, 200 ppm drift). Every figure is the TRUE mean
Cartesian pose error (link side, mm); the encoder-learned commands and the paper's feedforward
(eq. 4 trained on encoder-learned commands) for comparison. Mean and worst over the seeds.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import pathlearn as pl
from pathlearn.reports import demo as D

TRACKERS = {
    "demo's tracker": dict(D.TRACKER),
    "hard tracker": {**D.TRACKER, "latency": 0.005, "dropout": 0.01, "clock_drift": 200e-6},
}


def seeds_of(text: str) -> list[int]:
    if "-" in text:
        lo, hi = text.split("-")
        return list(range(int(lo), int(hi) + 1))
    return [int(s) for s in text.split(",")]


def one_seed(seed: int, iterations: int) -> dict:
    robot = pl.sim.ManutecR3(seed=seed)
    model, identification = D.identify_model(robot, seed)
    circle = D.learn_table1(robot, model, iterations, progress=False)
    training = D.learn_training_path(robot, model, iterations, progress=False)
    ff = D.fit_feedforward(training, model)
    limited: list[str] = []
    table1 = D.table1_result(robot, circle, ff, limited)
    table2 = D.table2_rows(robot, ff, limited)
    out = {"encoder-learned T1": table1.commands.true.pose_mean * 1e3, "eq4 rows": [r.feedforward.true.pose_mean * 1e3 for r in table2]}
    for label, settings in TRACKERS.items():
        started = time.perf_counter()
        truth = D.true_accuracy(robot, model, identification, table1, training, table2, seed=seed, iterations=iterations, tracker=settings, progress=False)
        best = truth.training.learned.best_iteration
        out[label] = {
            "T1": truth.circle_tracker.true.pose_mean * 1e3,
            "T1 sensed": truth.circle.learned.cartesian[truth.circle.learned.best_iteration].pose_mean * 1e3,
            "training": truth.training_true_mm[best],
            "rows": [r.tracker_trained.true.pose_mean * 1e3 for r in truth.table2],
            "s": time.perf_counter() - started,
        }
    out["names"] = [f"{r.path[:44]} {r.speed_mm_s}" for r in table2]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-4")
    parser.add_argument("--iterations", type=int, default=20)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    results = []
    for seed in seeds_of(args.seeds):
        r = one_seed(seed, args.iterations)
        results.append(r)
        cells = "  ".join(
            f"{label}: T1 {r[label]['T1']:.4f}, training {r[label]['training']:.4f}, Table 2 worst {max(r[label]['rows']):.3f} ({r[label]['s']:.0f} s)"
            for label in TRACKERS
        )
        print(f"seed {seed}: encoder-learned T1 {r['encoder-learned T1']:.3f} mm true; {cells}", flush=True)
    n = len(results)
    print(f"\nTRUE mean Cartesian pose error [mm] over {n} seeds ({args.seeds}): mean / worst")
    print(f"{'':<52} {'encoder-learned':>17}" + "".join(f" {label:>17}" for label in TRACKERS))

    def cell(values) -> str:
        return f"{np.mean(values):7.3f} / {np.max(values):6.3f}"

    print(
        f"{'Table 1 circle, learned commands':<52} {cell([r['encoder-learned T1'] for r in results]):>17}"
        + "".join(f" {cell([r[label]['T1'] for r in results]):>17}" for label in TRACKERS)
    )
    print(f"{'  (what the tracker saw, sensed)':<52} {'':>17}" + "".join(f" {cell([r[label]['T1 sensed'] for r in results]):>17}" for label in TRACKERS))
    print(f"{'training path, learned commands':<52} {'':>17}" + "".join(f" {cell([r[label]['training'] for r in results]):>17}" for label in TRACKERS))
    print("Table 2 with a feedforward (encoder-learned: eq. 4 as the paper; trackers: ours + static, tracker removed)")
    for i, name in enumerate(results[0]["names"]):
        print(
            f"  {name:<50} {cell([r['eq4 rows'][i] for r in results]):>17}"
            + "".join(f" {cell([r[label]['rows'][i] for r in results]):>17}" for label in TRACKERS)
        )
    worst = {label: max(max(r[label]["rows"]) for r in results) for label in TRACKERS}
    print("worst Table 2 row over all seeds: " + ", ".join(f"{label} {value:.3f} mm" for label, value in worst.items()))
    ratio = [r["hard tracker"]["T1"] / r["demo's tracker"]["T1"] for r in results]
    print(f"hard / demo's tracker, Table 1 learned: mean {np.mean(ratio):.2f}x, worst {np.max(ratio):.2f}x")


if __name__ == "__main__":
    main()
