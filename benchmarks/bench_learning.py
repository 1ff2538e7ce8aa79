"""Speed of the three learning levels: prints figures, asserts nothing.

    python benchmarks/bench_learning.py

- the O(N) correction (inverse Kalman filter, eq. 2) for N = 1e3 .. 1e6 samples on 6 joints,
  with the fitted exponent of time against N, and its speed-up over the dense solve at N = 4000;
- identification (eq. 1, order search and Kalman filter) of 1e5 samples on 6 joints;
- the streaming feedforward filter (eq. 4): median time per 6-joint step, and batch throughput.
"""

from __future__ import annotations

import time
from functools import partial

import numpy as np

import pathlearn as pl
from pathlearn.feedforward import Feedforward
from pathlearn.learning import inverse_kalman
from pathlearn.sim import LinearPlant

N_JOINTS, N_G, N_T = 6, 7, 3


def _best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def bench_correction(rng):
    g = [rng.uniform(0.0, 0.3, N_G) for _ in range(N_JOINTS)]

    def correct(e):
        return [inverse_kalman(e[:, j], g[j], N_T, noise_std=1e-5, prior_std=1e-3, smoothness=1e3) for j in range(N_JOINTS)]

    correct(rng.standard_normal((100, N_JOINTS)))  # compile
    sizes = np.array([10**3, 10**4, 10**5, 10**6])
    errors = {n: rng.standard_normal((n, N_JOINTS)) for n in sizes}
    times = np.array([_best_of(partial(correct, errors[n]), 5 if n < 10**6 else 3) for n in sizes])
    print(f"correction (inverse Kalman filter, n_g = {N_G}, {N_JOINTS} joints):")
    for n, t in zip(sizes, times):
        print(f"  N = {n:>8d}: {t * 1e3:9.2f} ms  ({t / n / N_JOINTS * 1e9:6.1f} ns per sample and joint)")
    slope = np.polyfit(np.log(sizes[1:]), np.log(times[1:]), 1)[0]
    print(f"  fitted exponent (N = 1e4 .. 1e6): time ~ N^{slope:.3f}")
    return g


def bench_dense(rng, g):
    n = 4000
    e = rng.standard_normal(n)
    m = n - N_T - 1
    G = np.zeros((n, m))
    for row in range(n):
        for i, gi in enumerate(g[0], start=1):
            G[row, max(row - N_T - i, 0)] += gi
    d2 = np.diff(np.eye(m), n=2, axis=0)
    prior = (np.eye(m) + 1e3 * d2.T @ d2) / 1e-3**2
    weight = 1.0 / 1e-5**2

    def dense():
        return np.linalg.solve(weight * G.T @ G + prior, weight * G.T @ e)

    fast = _best_of(lambda: inverse_kalman(e, g[0], N_T, noise_std=1e-5, prior_std=1e-3, smoothness=1e3), 20)
    slow = _best_of(dense, 3)
    agree = np.max(np.abs(dense() - inverse_kalman(e, g[0], N_T, noise_std=1e-5, prior_std=1e-3, smoothness=1e3)))
    print(f"dense regularised solve at N = {n} (one joint): {slow * 1e3:.1f} ms (forming GᵀG and solving) vs {fast * 1e3:.3f} ms")
    print(f"  speed-up {slow / fast:.0f}x; largest difference {agree:.2e} rad")


def bench_identification():
    n = 10**5
    plant = LinearPlant([[0.05, 0.15, 0.25, 0.22, 0.15, 0.1, 0.05, 0.03]] * N_JOINTS, n_t=N_T, resolution=1e-5, noise_std=2e-5, seed=0)
    run = plant.execute(pl.training_motion(plant, n_samples=n, seed=0))
    pl.identify(run.command[:300], run.measured[:300], dt=run.dt)  # compile
    t = _best_of(lambda: pl.identify(run.command, run.measured, dt=run.dt), 3)
    model = pl.identify(run.command, run.measured, dt=run.dt)
    print(f"identification of {n} samples x {N_JOINTS} joints (BIC over n_t 0..10, n_g 1..20, then the Kalman filter): {t:.2f} s")
    print(f"  found n_t = {model.n_t}, n_g = {model.n_g}")


def bench_feedforward(rng):
    ff = Feedforward.from_coefficients(rng.normal(0, 0.2, (N_JOINTS, 7)), n_t=(3,) * N_JOINTS, stride=2, command_dt=0.008)
    stream = ff.stream()
    w = rng.standard_normal((20000, N_JOINTS))
    for k in range(100):
        stream.step(w[k])
    per_step = []
    for k in range(100, w.shape[0]):
        t0 = time.perf_counter()
        stream.step(w[k])
        per_step.append(time.perf_counter() - t0)
    per_step = np.array(per_step) * 1e6
    print(f"streaming feedforward (n_w = 7, stride 2, lookahead {stream.lookahead} samples, {N_JOINTS} joints):")
    print(f"  step: median {np.median(per_step):.1f} us, 99th percentile {np.percentile(per_step, 99):.1f} us (cycle 8000 us)")
    big = rng.standard_normal((10**6, N_JOINTS))
    ff.apply(big[:100])
    t_apply = _best_of(lambda: ff.apply(big), 3)
    t_chunk = _best_of(lambda: ff.stream().process(big), 3)
    print(
        f"  batch: apply {big.shape[0] / t_apply / 1e6:.1f} M samples/s, stream.process {big.shape[0] / t_chunk / 1e6:.1f} M samples/s ({N_JOINTS} joints each)"
    )


def main():
    rng = np.random.default_rng(0)
    g = bench_correction(rng)
    bench_dense(rng, g)
    bench_identification()
    bench_feedforward(rng)


if __name__ == "__main__":
    main()
