"""How well the feedforward trained on ONE path corrects paths it never saw: prints, asserts nothing.

    PYTHONPATH=src python benchmarks/bench_generalization.py [--quick] [--seed 0 | --seeds 0-9] [--only paths,plant,r3,paper]

As the paper (sect. 3) and ``pathlearn demo``: on the simulated Manutec r3 (15 kg, ``--seed``)
the model of eq. (1) is identified at 16 ms from ``pl.training_motion`` executed, the commands of
the first path of Table 2 (horizontal + vertical circles, gripper upside, 500 mm/s) are learned
with ``pl.learn_path`` (20 iterations), and the feedforward is fitted to that one path. It is then
applied to the paths of the suite (``pathlearn.reports.generalization``; ``pathlearn demo`` runs
its test set), each planned within 40 % of every joint's speed and acceleration limit (the table
``paths`` says how much of each it uses):

- the TEST set: the figures the goal is judged on (shapes, speeds 100-600 mm/s, workspace
  regions, a moving wrist, payloads of 5 and 25 kg on a robot trained with 15 kg);
- the VALIDATION set: other paths, the only ones any choice of ours (taps, priors, terms) looked at
  (round 2 added a slow circle, a slow line and a circle with a tilting tool: round 1's set had
  no slow path, and no path moving joint 4, which the training path never moves).

For each path it prints the mean Cartesian pose error (encoders, mm; the paper's criterion) and
the factor over "without" of: the plain path ("without"), eq. (4) as the paper
(``pl.Feedforward(n_w=7)``), ours (``pl.Feedforward(**demo.OURS)``: ``n_w=11, prior="model",
n_r=19, direction="held"``, fitted with ``prior_runs=`` the excitation run: the model's preview
inverse as the prior mean, transient reversal taps on each joint's direction of motion held through
its stops, and for the joints the training path never moves the filter fitted to the excitation
run; every setting chosen on the validation set: the numbers of taps on a grid of n_w 5-15 and n_r
7-27, by the validation set's mean), and learning that path itself
(``learn_path``, 20 iterations). The ablation table shows what each part of "ours" adds, on both
sets, and what did not earn its place (round 1's free "level" reversal taps; the learning runs
and the excitation run as further training pairs for every joint). ``plant``: six-joint linear
plants with dead times, trained on a path at one frequency and tested at others: round 1's, and a
lightly damped one with longer dead times on which eq. (4) gains only about 15x, as the issue's
(22-33x since identify gives its joints the 30-90 taps their responses need).
``paper``: Table 1's circle and the rows of Table 2, eq. (4) and ours against the paper's figures.
``--seeds 0-9``: every part on each seed, mean and worst printed. ``--quick``: 5 learning
iterations and the first half of each set.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np

import pathlearn as pl
from pathlearn.learning import within_limits
from pathlearn.reports import demo
from pathlearn.reports import experiments as ex
from pathlearn.reports.generalization import MAX_USE, SUITE, joints_of, limit_use, robot_for

#: s, the learning period of the demo (twice the 8 ms command period).
PERIOD = 0.016


# --------------------------------------------------------------------------- the path suite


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


def pose_mm(robot, q, u) -> float:
    """Mean Cartesian pose error (encoders) of commands ``u`` for path ``q``, mm."""
    return 1e3 * pl.metrics.path_errors(robot.kinematics, q, robot.execute(u).measured).pose_mean


def ff_pose_mm(robot, q, ff) -> float:
    u, _ = within_limits(q, ff.apply(q), robot.limits, robot.dt)
    return pose_mm(robot, q, u)


#: The feedforwards compared: label -> (Feedforward hyper-parameters, data): "path" the training
#: path alone; "prior run" the excitation run fitted first as the prior (``fit(prior_runs=...)``);
#: "as data" the learning runs and the excitation run as further training pairs.
METHODS = {
    "eq. (4) as the paper": (dict(n_w=7), "path"),
    "+ model prior": (dict(n_w=7, prior="model"), "path"),
    "round 1: + level reversal taps": (dict(n_w=7, prior="model", n_r=11, reversal="level", reversal_speed=0.005), "path"),
    "reversal taps, zero prior": (dict(n_w=7, n_r=11), "path"),
    "model prior + reversal taps": (dict(n_w=7, prior="model", n_r=11), "path"),
    "round 2: + excitation run as prior": (dict(n_w=7, prior="model", n_r=11), "prior run"),
    "round 3: + held directions": (dict(n_w=7, prior="model", n_r=11, direction="held"), "prior run"),
    "ours: + n_w 11, n_r 19 (validation)": (demo.OURS, "prior run"),
    "eq. (4) + excitation run as prior": (dict(n_w=7), "prior run"),
    "ours, runs + excitation as data": (dict(n_w=7, prior="model", n_r=11, direction="held"), "as data"),
}
MAIN = ("eq. (4) as the paper", "ours: + n_w 11, n_r 19 (validation)")


def fit_all(trained: Trained) -> dict:
    """Every method's filter, fitted to the one training path (and, where said, to the pairs
    (measured, command) of its learning runs and of the excitation run: commands that make the
    robot follow what was measured)."""
    out = {}
    for label, (params, data) in METHODS.items():
        ws, us = [trained.q], [trained.learned.commands]
        if data == "as data":
            runs = (*trained.learned.runs, trained.excitation)
            ws += [pl.TimeSeries(np.asarray(r.measured), r.dt) for r in runs]
            us += [pl.TimeSeries(np.asarray(r.command), r.dt) for r in runs]
        prior_runs = trained.excitation if data == "prior run" else None
        out[label] = pl.Feedforward(**params).fit(ws, us, model=trained.model, prior_runs=prior_runs)
    return out


def run_suite(trained: Trained, ffs: dict, seed: int, iterations: int, quick: bool) -> dict:
    """{case name: {"without", method labels..., "learning"} mm} over the suite."""
    results = {}
    for group in ("test", "validation"):
        cases = [(i, c) for i, c in enumerate(SUITE) if c.group == group]
        if quick:
            cases = cases[: (len(cases) + 1) // 2]
        for i, case in cases:
            robot = robot_for(i, seed, case.payload)
            q = joints_of(case, robot)
            row = {"without": pose_mm(robot_for(i, seed, case.payload), q, q)}
            for label, ff in ffs.items():
                row[label] = ff_pose_mm(robot_for(i, seed, case.payload), q, ff)
            learned = pl.learn_path(robot_for(i, seed, case.payload), q, trained.model, iterations=iterations, progress=False)
            row["learning"] = 1e3 * learned.history[learned.best_iteration].cartesian.pose_mean
            results[case.name] = (group, row)
    return results


def print_suite(results: dict) -> None:
    cols = ("without", *MAIN, "learning")
    heads = ("without", "eq. (4)", "ours", "learning")
    print("\nmean Cartesian pose error, mm (factor over without); trained on ONE path (Table 2's first, 500 mm/s, 15 kg)")
    print(f"  {'set':<10} {'path':<54} " + " ".join(f"{h:>16}" for h in heads))
    for name, (group, row) in results.items():
        cells = [f"{row['without']:8.3f}        "] + [f"{row[c]:8.4f} ({row['without'] / row[c]:5.0f}x)" for c in cols[1:]]
        goal = "" if row["without"] / row[MAIN[1]] >= 100 and row[MAIN[1]] <= 0.15 else "  (ours misses >= 100x and <= 0.15 mm)"
        print(f"  {group:<10} {name:<54} " + " ".join(cells) + goal)


def print_ablation(results: dict) -> None:
    print("\nablation: each addition over eq. (4), mean / worst pose error mm and the smallest factor, per set")
    print(f"  {'feedforward':<36} {'test mean':>9} {'worst':>7} {'min x':>6}   {'valid. mean':>11} {'worst':>7} {'min x':>6}")
    for label in (*METHODS, "learning"):
        cells = []
        for group in ("test", "validation"):
            rows = [row for g, row in results.values() if g == group]
            errs = np.array([row[label] for row in rows])
            factor = min(row["without"] / row[label] for row in rows)
            cells.append(f"{errs.mean():9.4f} {errs.max():7.4f} {factor:6.0f}")
        print(f"  {label:<36} {cells[0]}   {'':>2}{cells[1]}")


# --------------------------------------------------------------------------- the linear plant


@dataclass(frozen=True)
class PlantCase:
    """A six-joint linear plant (second-order joints behind dead times of 8 ms samples), the
    frequency of its training sines, and the frequencies of its validation and test sines (Hz)."""

    name: str
    natural_frequency: tuple  # rad/s
    damping: tuple
    n_t: tuple  # samples of 8 ms
    train_hz: float
    validation_hz: tuple
    test_hz: tuple

    def plant(self, seed: int):
        return pl.sim.LinearPlant.second_order(list(self.natural_frequency), list(self.damping), n_t=list(self.n_t), resolution=1e-5, noise_std=2e-5, seed=seed)


PLANTS = (
    # round 1's: well damped, short dead times; eq. (4) already 72x at 5 times the training frequency
    PlantCase("round 1", (30.0, 40.0, 50.0, 35.0, 60.0, 45.0), (0.6, 0.7, 0.8, 0.5, 0.7, 0.9), (1, 2, 3, 2, 1, 2), 0.5, (0.8, 2.0), (0.2, 1.5, 2.5)),
    # round 2, as hard as the (eq. 4 about 10x): lightly damped joints of 1.9-4 Hz, dead
    # times of 24-40 ms (half-samples at 16 ms on three joints), tested at 7-8 times the training
    # frequency; fixed (and eq. 4 measured) before ours was
    PlantCase("light damping", (12.0, 16.0, 20.0, 14.0, 25.0, 18.0), (0.2, 0.25, 0.3, 0.2, 0.35, 0.25), (3, 4, 5, 4, 3, 5), 0.3, (1.0, 1.5), (2.0, 2.5)),
)


def _sines(freq: float, seed: int, seconds: float = 6.0, rest: float = 0.5, amplitude: float = 0.2, dt: float = 0.008):
    """Each joint one sine of ``freq`` Hz (random phase) under a sin² envelope, at rest before and after."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round((seconds + 2 * rest) / dt)) + 1) * dt
    envelope = np.sin(np.pi * np.clip((t - rest) / seconds, 0.0, 1.0)) ** 2
    w = amplitude * envelope[:, None] * np.sin(2 * np.pi * freq * (t - rest)[:, None] + rng.uniform(0, 2 * np.pi, 6))
    return pl.TimeSeries(w, dt)


def plant_factors(case: PlantCase, seed: int, iterations: int) -> tuple[dict, dict]:
    """({label: {(group, Hz): factor}}, facts): the factor of the rms joint error (true output)
    over without, for every method but "as data", on a fresh plant of another noise seed."""
    plant = case.plant(seed)
    run = plant.execute(pl.training_motion(plant, period=PERIOD, seed=seed))
    model = pl.identify(run.command, run.measured, dt=run.dt, period=PERIOD)
    w_train = _sines(case.train_hz, seed)
    learned = pl.learn_path(plant, w_train, model, iterations=iterations, progress=False)
    ffs = {
        label: pl.Feedforward(**params).fit(w_train, learned.commands, model=model, prior_runs=run if data == "prior run" else None)
        for label, (params, data) in METHODS.items()
        if data != "as data"
    }

    def rms(w, u):
        return float(np.sqrt(np.mean((np.asarray(w) - case.plant(seed + 1).execute(u).true) ** 2)))

    out: dict = {label: {} for label in ffs}
    for group, freqs in (("test", case.test_hz), ("validation", case.validation_hz)):
        for k, f in enumerate(freqs):
            w = _sines(f, seed + 10 + k)
            base = rms(w, w)
            for label, ff in ffs.items():
                out[label][(group, f)] = base / rms(w, ff.apply(w))
    facts = {"n_t": model.n_t, "n_g": model.n_g, "own": rms(w_train, w_train) / rms(w_train, learned.commands)}
    return out, facts


def run_plant(seed: int, iterations: int, *, show: bool = True) -> dict:
    """Print the factors per plant; return {plant name: factors}."""
    results = {}
    for case in PLANTS:
        factors, facts = plant_factors(case, seed, iterations)
        results[case.name] = factors
        if not show:
            continue
        print(
            f"\nlinear plant '{case.name}': second-order joints of {min(case.natural_frequency):g}-{max(case.natural_frequency):g} rad/s, "
            f"damping {min(case.damping):g}-{max(case.damping):g}, dead times {min(case.n_t)}-{max(case.n_t)} samples of 8 ms, noise and quantization;"
        )
        print(f"  identified n_t = {facts['n_t']}, n_g = {facts['n_g']} at {PERIOD * 1e3:g} ms; trained on sines of {case.train_hz} Hz")
        print(f"  factor of the rms joint error over without; learning its own path: {facts['own']:.0f}x")
        print(f"  {'set':<10} {'Hz':>4} " + " ".join(f"{label[:20]:>21}" for label in factors))
        for key in factors[MAIN[0]]:
            print(f"  {key[0]:<10} {key[1]:4.1f} " + " ".join(f"{factors[label][key]:20.0f}x" for label in factors))
    return results


# --------------------------------------------------------------------------- the paper's tables

PAPER_TABLE2 = {  # mm, the paper's Table 2 "with feedforward control"
    (ex.TRAINING_PATH, 500): 0.187,
    (ex.TRAINING_PATH, 250): 0.130,
    (ex.TABLE1_PATH, 375): 0.216,
    (ex.TABLE1_PATH, 188): 0.134,
    ("vert. circle, gripper downside", 375): 0.182,
    ("vert. circle, gripper downside", 188): 0.121,
    ("hor. circles, gripper upside, x = 100 ... 650 mm", 375): 0.160,
    ("hor. circles, gripper upside, x = 100 ... 650 mm", 188): 0.123,
    ("hor. rectangles, gripper upside, x = 125 ... 650 mm", 375): 0.185,
    ("hor. rectangles, gripper upside, x = 125 ... 650 mm", 188): 0.155,
}


def run_paper(trained: Trained, ffs: dict, seed: int, *, show: bool = True) -> dict:
    """{(path, mm/s): {"without", *MAIN} mm} over Table 1's circle and the rows of Table 2."""
    rows = {}
    for k, (name, speed) in enumerate(PAPER_TABLE2):
        robot = pl.sim.ManutecR3(seed=1000 * (seed + 1) + 500 + k)
        q = ex.joint_path(robot, name, speed)[1]
        row = {"without": pose_mm(pl.sim.ManutecR3(seed=1000 * (seed + 1) + 500 + k), q, q)}
        for label in MAIN:
            row[label] = ff_pose_mm(pl.sim.ManutecR3(seed=1000 * (seed + 1) + 500 + k), q, ffs[label])
        rows[(name, speed)] = row
    if show:
        print("\nthe paper's paths (Table 1: hor. circle, gripper downside, 375 mm/s; Table 2), mean pose error mm")
        print(f"  {'path':<52} {'mm/s':>5} {'without':>8} {'eq. (4)':>8} {'ours':>8} {'paper':>7}")
        for (name, speed), row in rows.items():
            paper = PAPER_TABLE2[(name, speed)]
            mark = "" if row[MAIN[1]] <= paper else "  (above the paper)"
            goal = "  (Table 1's goal <= 0.06)" if (name, speed) == (ex.TABLE1_PATH, 375) else ""
            print(f"  {name[:52]:<52} {speed:5d} {row['without']:8.3f} {row[MAIN[0]]:8.4f} {row[MAIN[1]]:8.4f} {paper:7.3f}{mark}{goal}")
    return rows


def run_stream(ff) -> None:
    stream = ff.stream()
    w = np.random.default_rng(0).normal(0.0, 0.1, (20000, ff.r_.shape[0]))
    for k in range(200):
        stream.step(w[k])
    times = []
    for k in range(200, w.shape[0]):
        t0 = time.perf_counter()
        stream.step(w[k])
        times.append(time.perf_counter() - t0)
    times_us = np.array(times) * 1e6
    print(
        f"\nours online: stream step median {np.median(times_us):.1f} us, 99th percentile {np.percentile(times_us, 99):.1f} us "
        f"({ff.r_.shape[0]} joints, lookahead {stream.lookahead} samples, {ff.r_r_.shape[1]} reversal taps per joint)"
    )


def _seeds(text: str) -> list[int]:
    """``"0-9"`` or ``"0,3,5"`` -> the seeds."""
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi) + 1)) if hi else [int(lo)]
    return out


def run_seeds(seeds: list[int], iterations: int, quick: bool, parts: set) -> None:
    """Every part on each seed (robot noise, excitation, plant noise); print mean and worst."""
    suites, papers, plants = [], [], []
    for seed in seeds:
        t0 = time.perf_counter()
        if parts & {"r3", "paper"}:
            trained = train(seed, iterations)
            ffs = fit_all(trained)
            if "r3" in parts:
                suites.append(run_suite(trained, ffs, seed, iterations, quick))
            if "paper" in parts:
                papers.append(run_paper(trained, ffs, seed, show=False))
        if "plant" in parts:
            plants.append(run_plant(seed, iterations, show=False))
        print(f"  seed {seed} done ({time.perf_counter() - t0:.0f} s)", flush=True)
    n = len(seeds)
    if suites:
        print(f"\nover {n} seeds ({seeds[0]}-{seeds[-1]}): mean Cartesian pose error mm, mean / worst over the seeds, and the smallest factor")
        heads = ("without", "eq. (4)", "ours", "learning")
        print(f"  {'set':<10} {'path':<54} " + " ".join(f"{h:>22}" for h in heads) + "  goal on every seed")
        for name, (group, _) in suites[0].items():
            rows = [r[name][1] for r in suites]
            cells = [f"{np.mean([r['without'] for r in rows]):8.3f} {max(r['without'] for r in rows):7.3f}      "]
            for c in (*MAIN, "learning"):
                errs = np.array([r[c] for r in rows])
                factor = min(r["without"] / r[c] for r in rows)
                cells.append(f"{errs.mean():7.4f} {errs.max():7.4f} {factor:5.0f}x")
            ours = [r[MAIN[1]] for r in rows]
            met = all(r["without"] / r[MAIN[1]] >= 100 and r[MAIN[1]] <= 0.15 for r in rows)
            worse = max(r[MAIN[1]] / r[MAIN[0]] for r in rows)
            print(
                f"  {group:<10} {name:<54} " + " ".join(cells) + f"  {'yes' if met else 'no'} ({sum(o > 0.15 for o in ours)} seeds > 0.15 mm)"
                f"; ours / eq. (4) at most {worse:.2f}"
            )
        print(f"\nablation over {n} seeds: mean of the set's mean, worst path on any seed (mm), smallest factor")
        print(f"  {'feedforward':<36} {'test mean':>9} {'worst':>7} {'min x':>6}   {'valid. mean':>11} {'worst':>7} {'min x':>6}")
        for label in (*METHODS, "learning"):
            cells = []
            for group in ("test", "validation"):
                rows = [row for r in suites for g, row in r.values() if g == group]
                means = [np.mean([row[label] for g, row in r.values() if g == group]) for r in suites]
                cells.append(f"{np.mean(means):9.4f} {max(row[label] for row in rows):7.4f} {min(row['without'] / row[label] for row in rows):6.0f}")
            print(f"  {label:<36} {cells[0]}   {'':>2}{cells[1]}")
    if papers:
        print(f"\nthe paper's paths over {n} seeds, mean pose error mm: mean / worst, and on how many seeds ours is above the paper")
        print(f"  {'path':<52} {'mm/s':>5} {'eq. (4)':>16} {'ours':>16} {'paper':>7} {'above':>6}")
        for key, paper in PAPER_TABLE2.items():
            cells = []
            for c in MAIN:
                errs = np.array([p[key][c] for p in papers])
                cells.append(f"{errs.mean():7.4f} {errs.max():7.4f} ")
            above = sum(p[key][MAIN[1]] > paper for p in papers)
            worse = max(p[key][MAIN[1]] / p[key][MAIN[0]] for p in papers)
            print(f"  {key[0][:52]:<52} {key[1]:5d} {cells[0]:>16} {cells[1]:>16} {paper:7.3f} {above:6d}  ours / eq. (4) at most {worse:.2f}")
        t1 = [p[(ex.TABLE1_PATH, 375)][MAIN[1]] for p in papers]
        print(f"  Table 1's feedforward (ours): {np.mean(t1):.4f} mm mean, {max(t1):.4f} worst; goal <= 0.06 on {sum(t <= 0.06 for t in t1)} of {n} seeds")
    if plants:
        for case in PLANTS:
            print(f"\nlinear plant '{case.name}' over {n} seeds: factor over without, mean / smallest")
            labels = list(plants[0][case.name])
            print(f"  {'set':<10} {'Hz':>4} " + " ".join(f"{label[:20]:>21}" for label in labels))
            for key in plants[0][case.name][MAIN[0]]:
                cells = [f"{np.mean([p[case.name][lab][key] for p in plants]):9.0f} / {min(p[case.name][lab][key] for p in plants):7.0f}" for lab in labels]
                print(f"  {key[0]:<10} {key[1]:4.1f} " + " ".join(f"{c:>21}" for c in cells))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="5 learning iterations, the first half of each set")
    parser.add_argument("--seed", type=int, default=0, help="seed of the robot's noise and of the identification excitation")
    parser.add_argument("--only", default="paths,plant,r3,paper", help="comma-separated parts among paths, plant, r3, paper")
    parser.add_argument("--seeds", help="e.g. 0-9: run every part on each seed and print the mean and the worst (instead of --seed)")
    args = parser.parse_args(argv)
    parts = set(args.only.split(","))
    t0 = time.perf_counter()
    if args.seeds:
        run_seeds(_seeds(args.seeds), 5 if args.quick else 20, args.quick, parts)
        print(f"\n({time.perf_counter() - t0:.0f} s)")
        return 0
    robot = pl.sim.ManutecR3(seed=args.seed)
    if "paths" in parts:
        print_paths(robot)
    iterations = 5 if args.quick else 20
    if parts & {"r3", "paper"}:
        trained = train(args.seed, iterations)
        ffs = fit_all(trained)
        print(
            f"\ntrained: model n_t = {trained.model.n_t}, n_g = {trained.model.n_g}; training path learned to "
            f"{1e3 * trained.learned.history[trained.learned.best_iteration].cartesian.pose_mean:.4f} mm ({iterations} iterations)"
        )
        if "r3" in parts:
            results = run_suite(trained, ffs, args.seed, iterations, args.quick)
            print_suite(results)
            print_ablation(results)
        if "paper" in parts:
            run_paper(trained, ffs, args.seed)
        run_stream(ffs[MAIN[1]])
    if "plant" in parts:
        run_plant(args.seed, iterations)
    print(f"\n({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
