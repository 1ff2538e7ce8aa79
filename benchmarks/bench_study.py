"""Wall time of a fixed study on 1 and 2 local Dask workers, and the speed-up. Prints figures, asserts nothing.

    python benchmarks/bench_study.py [--workers 1,2] [--repeat 1] [--iterations 10]

The grid (:data:`GRID`): 3 payloads x 2 seeds = 6 robots, 3 paths (a circle at two speeds and a
vertical rectangle), methods eq4, ours and learn: 54 jobs, each robot identified and trained
once. For each number of workers, a fresh ``LocalCluster(n_workers=N, threads_per_worker=1)``
(``pl.study.connect``): its start-up, the workers' warm-up (the numba kernels from the cache) and
the study itself are timed apart; the study's time is the speed-up's. Every run's rows are
compared with the first one's (the wall-time columns aside): the same seeds give the same
figures on any number of workers. CPU is the processor time the workers spent in the study
(``time.process_time`` on each, summed); CPU/study is how many cores they had on average: about
N when the machine's cores are theirs, less when other work shares them. Busy is the share of
the study's time the workers spent computing tasks (Dask's task stream): below 100 % when the
scheduling left a worker waiting. Then what one job of each kind costs (the ``*wall_s``
columns), which is why a robot is trained once and not once per job. The load average before
and after is printed: other work on the machine lowers the speed-up.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import pandas as pd
from distributed import get_task_stream

import pathlearn as pl

GRID = {
    "study": {"name": "bench", "methods": ["eq4", "ours", "learn"]},
    "robot": {"payload": [5.0, 15.0, 25.0], "seed": [0, 1]},
    "learning": {"iterations": 10},
    "training": {"shape": "paper", "speed": 0.5},
    "paths": [
        {"shape": "circle", "size": 0.15, "speed": [0.2, 0.4], "region": "centre"},
        {"shape": "rectangle", "size": 0.3, "speed": 0.3, "region": "front", "plane": "vertical"},
    ],
}


def once(workers: int, spec: dict) -> tuple[dict, pd.DataFrame]:
    """One run of the study on a fresh local cluster of ``workers``: the times (s) and the table."""
    from pathlearn.study._dask import WarmUp

    start = time.perf_counter()
    with pl.study.connect(workers=workers) as client:
        started = time.perf_counter()
        client.register_plugin(WarmUp(), name=WarmUp.name)  # what run() does first, timed apart here
        cpu_before = client.run(time.process_time)
        warmed = time.perf_counter()
        with get_task_stream(client) as stream:
            table = pl.study.run(spec, client, progress=False)
        done = time.perf_counter()
        cpu = sum(client.run(time.process_time).values()) - sum(cpu_before.values())
    busy = sum(s["stop"] - s["start"] for task in stream.data for s in task["startstops"] if s["action"] == "compute")
    return {"start_s": started - start, "warm_up_s": warmed - started, "study_s": done - warmed, "cpu_s": cpu, "busy": busy / (done - warmed) / workers}, table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", default="1,2", help="numbers of workers, comma-separated (default 1,2)")
    parser.add_argument("--repeat", type=int, default=1, help="runs per number of workers; the best and the median are printed")
    parser.add_argument("--iterations", type=int, default=GRID["learning"]["iterations"], help="learning iterations (default 10)")
    args = parser.parse_args()
    spec = dict(GRID, learning={"iterations": args.iterations})
    n_jobs = len(pl.study.read_spec(spec).jobs)
    counts = [int(n) for n in args.workers.split(",")]
    print(f"study: {n_jobs} jobs (6 robots x 3 paths x 3 methods), {args.iterations} learning iterations; {os.cpu_count()} cores")
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(
        f"{'workers':>7} {'run':>3} {'start [s]':>10} {'warm-up [s]':>12} {'study [s]':>10} {'jobs/s':>7} {'CPU [s]':>8} {'CPU/study':>9} {'busy':>5}  rows as the first run's"
    )
    reference = None
    best: dict[int, float] = {}
    median: dict[int, float] = {}
    for n in counts:
        times = []
        for r in range(args.repeat):
            t, table = once(n, spec)
            same = "-"
            if reference is None:
                reference = table
            else:
                a, b = (x.drop(columns=list(pl.study.WALL_COLUMNS)) for x in (reference, table))
                same = "identical" if a.equals(b) else "DIFFERENT"
            times.append(t["study_s"])
            print(
                f"{n:>7} {r + 1:>3} {t['start_s']:>10.2f} {t['warm_up_s']:>12.2f} {t['study_s']:>10.2f} {n_jobs / t['study_s']:>7.2f} "
                f"{t['cpu_s']:>8.2f} {t['cpu_s'] / t['study_s']:>9.2f} {t['busy']:>5.0%}  {same}",
                flush=True,
            )
        best[n], median[n] = min(times), statistics.median(times)
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    base = counts[0]
    for n in counts[1:]:
        print(f"speed-up {n} workers over {base}: {best[base] / best[n]:.2f}x (best runs), {median[base] / median[n]:.2f}x (medians); goal >= 1.7x on 2 cores")
    assert reference is not None
    t = reference
    robots = t.drop_duplicates(["payload_kg", "seed"])
    per = {m: t.loc[t["method"] == m, "wall_s"].mean() for m in ("eq4", "ours", "learn")}
    print(
        f"one robot: identification {robots['identify_wall_s'].mean():.2f} s, training (learn the training path, fit both) {robots['train_wall_s'].mean():.2f} s; "
        f"one job: eq4 {per['eq4']:.3f} s, ours {per['ours']:.3f} s, learn {per['learn']:.3f} s"
    )
    total = t["wall_s"].sum() + robots["identify_wall_s"].sum() + robots["train_wall_s"].sum()
    per_job = t["wall_s"].sum() + len(t) * robots["identify_wall_s"].mean() + (t["method"] != "learn").sum() * robots["train_wall_s"].mean()
    print(f"work: {total:.1f} s with a robot trained once; {per_job:.1f} s if every job identified and trained its own ({per_job / total:.1f}x)")


if __name__ == "__main__":
    main()
