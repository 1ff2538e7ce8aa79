"""Learning over seeds: does Tables 1-2's learning reach the paper whatever the seed? Prints figures, asserts nothing.

    python benchmarks/bench_seeds.py [--seeds 0-9] [--quick] [--identify demo|default|default-motion] [--feedforward paper|ours]

For each seed, the demo's own stages (:mod:`pathlearn.reports.demo`, without Table 3): the
identification experiment, Table 1's circle learned, the training path learned, the feedforward
fitted to it, Table 1's feedforward column and Table 2's feedforward rows. Per seed it prints
the identified n_g, Table 1's learned commands (pose, path and trailing error, and the worst joint
against the paper's), Table 1's feedforward, the training path's learned pose error, Table 2's
worst row against the paper, how many of the 28 learning figures (Table 1's two learned columns,
nine each, and Table 2's ten feedforward rows) are above the paper's, the learner's runs and what
it did beyond the plain step; then the mean and the worst over the seeds.

``--identify default``: the model from ``pl.identify(u, y, dt=...)`` on the demo's identification
run without expert arguments (the learning then runs at the period identify chose) instead of the
demo's ``period=0.016``; ``--identify default-motion``: the same on ``training_motion(robot)``
with its defaults. ``--feedforward ours``: Table 1's and 2's feedforward is
the demo's "beyond the paper" one (``demo.fit_ours``: the model's preview inverse as prior,
reversal taps, the identification run for joints the training path does not move, as
``benchmarks/bench_generalization.py``), instead of the demo's eq. (4).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import pathlearn as pl
from pathlearn.identification import training_motion
from pathlearn.reports import demo
from pathlearn.reports.paper import TABLE1, TABLE2
from pathlearn.sim import ManutecR3

CRITERIA = tuple(TABLE1["commands"])  # joint1_mrad .. trailing_mm


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def _model(robot, seed: int, how: str):
    """The joint models and the identification run they come from."""
    if how == "demo":
        return demo.identify_model(robot, seed)
    period = demo.LEARNING_PERIOD if how == "default" else None  # the demo's run, or training_motion's defaults
    run = robot.execute(training_motion(robot, period=period, seed=seed))
    return pl.identify(run.command, run.measured, dt=run.dt), run


def _actions(learned) -> int:
    return sum(len(getattr(it, "actions", ())) for it in learned.history)


def one_seed(seed: int, iterations: int, how: str, feedforward: str = "paper") -> dict:
    t0 = time.perf_counter()
    robot = ManutecR3(seed=seed)
    model, excitation = _model(robot, seed, how)
    table1_learning = demo.learn_table1(robot, model, iterations, progress=False)
    training = demo.learn_training_path(robot, model, iterations, progress=False)
    ff = demo.fit_feedforward(training, model) if feedforward == "paper" else demo.fit_ours(training, model, excitation)
    limited: list[str] = []
    table1 = demo.table1_result(robot, table1_learning, ff, limited).table()
    table2 = [row.table() for row in demo.table2_rows(robot, ff, limited)]
    above = [f"T1 commands {c}" for c in CRITERIA if table1["commands"][c] > TABLE1["commands"][c]]
    above += [f"T1 feedforward {c}" for c in CRITERIA if table1["feedforward"][c] > TABLE1["feedforward"][c]]
    ratios = [row["feedforward_mm"] / paper["feedforward_mm"] for row, paper in zip(table2, TABLE2)]
    above += [f"T2 row {i + 1}" for i, r in enumerate(ratios) if r > 1.0]
    joints = [table1["commands"][f"joint{j}_mrad"] / TABLE1["commands"][f"joint{j}_mrad"] for j in range(1, 7)]
    learned = (table1_learning.learned, training.learned)
    return {
        "seed": seed,
        "n_g": model.n_g,
        "dt_ms": model.dt * 1e3,
        "t1": [table1["commands"][c] for c in ("pose_mm", "path_mm", "trailing_mm")],
        "worst_joint": (int(np.argmax(joints)) + 1, float(np.max(joints))),
        "t1_ff": table1["feedforward"]["pose_mm"],
        "train": training.learned.history[training.learned.best_iteration].cartesian.pose_mean * 1e3,
        "t2_worst": (int(np.argmax(ratios)) + 1, float(np.max(ratios))),
        "t2_mean": float(np.mean([row["feedforward_mm"] for row in table2])),
        "above": above,
        "runs": tuple(r.n_iterations for r in learned),
        "acts": tuple(_actions(r) for r in learned),
        "stop": table1_learning.learned.stop_reason,
        "s": time.perf_counter() - t0,
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-9", help="e.g. 0-9 or 0,3,5-7 (default 0-9)")
    parser.add_argument("--quick", action="store_true", help="5 learning iterations instead of 20")
    parser.add_argument(
        "--identify", choices=("demo", "default", "default-motion"), default="demo", help="the demo's period=0.016 model, or identify's defaults"
    )
    parser.add_argument("--feedforward", choices=("paper", "ours"), default="paper", help="the demo's eq. (4), or bench_generalization's ours")
    args = parser.parse_args(argv)
    iterations = 5 if args.quick else 20
    how = {
        "demo": "period=0.016 (the demo)",
        "default": "pl.identify defaults on the demo's run",
        "default-motion": "pl.identify defaults on training_motion defaults",
    }
    print(
        f"{iterations} iterations, model: {how[args.identify]}, feedforward: {'eq. (4) (the demo)' if args.feedforward == 'paper' else 'ours (demo.fit_ours)'}"
    )
    print("paper: Table 1 learned commands pose/path/trailing 0.069/0.046/0.051 mm, feedforward 0.216 mm; Table 2 per row")
    head = f"{'seed':>4} {'model':>5} {'n_g':<22} {'T1 learned pose/path/trail mm':>29} {'worst joint':>12} {'T1 ff':>6} {'train':>6} {'T2 mean':>7} {'T2 worst':>10} {'above':>5} {'runs':>6} {'acts':>5} {'s':>5}"
    print(head)
    rows = []
    for seed in _seeds(args.seeds):
        r = one_seed(seed, iterations, args.identify, args.feedforward)
        rows.append(r)
        t1 = "/".join(f"{v:.3f}" for v in r["t1"])
        joint, t2 = f"j{r['worst_joint'][0]} {r['worst_joint'][1]:.2f}x", f"r{r['t2_worst'][0]} {r['t2_worst'][1]:.2f}x"
        runs, acts = "+".join(map(str, r["runs"])), "+".join(map(str, r["acts"]))
        print(
            f"{r['seed']:>4} {r['dt_ms']:>3.0f}ms {' '.join(map(str, r['n_g'])):<22} {t1:>29} {joint:>12} {r['t1_ff']:>6.3f} "
            f"{r['train']:>6.3f} {r['t2_mean']:>7.3f} {t2:>10} {len(r['above']):>5} {runs:>6} {acts:>5} {r['s']:>5.1f}",
            flush=True,
        )
    print("Table 1 stop reasons:")
    for r in rows:
        print(f"  seed {r['seed']}: {r['stop']}")
    print("above the paper:")
    for r in rows:
        if r["above"]:
            print(f"  seed {r['seed']}: {', '.join(r['above'])}")
    t1 = np.array([r["t1"] for r in rows])
    for what, f in (("mean", np.mean), ("worst", np.max)):
        print(
            f"{what:>5}: T1 learned {'/'.join(f'{v:.3f}' for v in f(t1, axis=0))} mm (paper 0.069/0.046/0.051), worst joint {f([r['worst_joint'][1] for r in rows]):.2f}x the paper's, "
            f"T1 ff {f([r['t1_ff'] for r in rows]):.3f} mm (paper 0.216), train {f([r['train'] for r in rows]):.3f} mm, "
            f"T2 ff mean {f([r['t2_mean'] for r in rows]):.3f} mm (paper {np.mean([p['feedforward_mm'] for p in TABLE2]):.3f}), T2 worst row {f([r['t2_worst'][1] for r in rows]):.2f}x, "
            f"figures above the paper {f([len(r['above']) for r in rows]):.1f}"
        )
    print(
        f"seeds with every learning figure at or below the paper: {sum(not r['above'] for r in rows)} of {len(rows)}; total {sum(r['s'] for r in rows):.0f} s"
    )


if __name__ == "__main__":
    main()
