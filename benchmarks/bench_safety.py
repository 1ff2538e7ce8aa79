"""Cost of one ``guard`` call for six joints (the Manutec r3 limits, 4 ms cycle): the common case
(a feasible proposal sent unchanged), clamping (a proposal that jumps), braking (missed cycles)
and following with a nominal and max_deviation. Median and p99 per call, in microseconds.

Run: ``PYTHONPATH=src python benchmarks/bench_safety.py``
"""

import time

import numpy as np

import pathlearn as pl
from pathlearn.robots import SafetyConfig, SafetyState, guard


def _per_call(config, state, proposals, nominals=None, repeats: int = 5) -> np.ndarray:
    """(repeats * len(proposals),) s, wall time of each guard call."""
    times = np.empty(repeats * len(proposals))
    i = 0
    clock = time.perf_counter
    for _ in range(repeats):
        s = state
        for k, x in enumerate(proposals):
            nom = None if nominals is None else nominals[k]
            t0 = clock()
            _, s, _ = guard(config, s, x, nom)
            times[i] = clock() - t0
            i += 1
    return times


def main(cycles: int = 20_000) -> None:
    robot = pl.sim.ManutecR3(dt=0.004)
    limits, dt = robot.limits, robot.dt
    t = np.arange(cycles + 1) * dt
    path = robot.home + 0.3 * np.sin(2 * np.pi * 0.2 * t[:, None] + np.linspace(0, np.pi, 6)) * (1 - np.cos(2 * np.pi * t[:, None] / t[-1])) / 2
    limits.check(path, dt)
    plain = SafetyConfig(limits, dt)
    bounded = SafetyConfig(limits, dt, max_deviation=0.02)
    start = SafetyState.at_rest(plain, path[0])
    jumps = list(path[1:] + 0.5 * (np.arange(cycles)[:, None] // 500 % 2))  # a 0.5 rad step every 2 s
    cases = {
        "pass (feasible proposal)": (plain, list(path[1:]), None),
        "clamped (0.5 rad steps)": (plain, jumps, None),
        "clamped every cycle (target +3 rad)": (plain, [robot.home + 3.0] * cycles, None),
        "braking / hold (missed)": (SafetyConfig(limits, dt, watchdog_cycles=10**9), [None] * cycles, None),
        "pass with nominal, max_deviation": (bounded, list(path[1:] + 0.01 * np.sin(3 * t[1:, None])), list(path[1:])),
    }
    print(f"guard, 6 joints, {cycles} cycles x 5, {dt * 1e3:g} ms cycle (microseconds per call)")
    for label, (config, proposals, nominals) in cases.items():
        _per_call(config, start, proposals[:1000], None if nominals is None else nominals[:1000], repeats=1)  # warm-up
        times = _per_call(config, start, proposals, nominals) * 1e6
        print(f"  {label:37s} median {np.median(times):6.2f}  p99 {np.percentile(times, 99):6.2f}  max {times.max():7.1f}")


if __name__ == "__main__":
    main()
