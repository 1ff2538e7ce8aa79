"""Real-time factor of the simulated Manutec r3: a 10 s six-axis run after JIT warm-up, and a
contour-tracking circle with and without the contact, and the cost of one ``stepper.step()``
(a 4 ms command cycle, the interface of simulated real-time controllers).

The kernels are compiled with ``cache=True``: the first call on a machine compiles and writes
the cache, later processes load it. The warm-up time printed below is that first call (cache
load or compile); the timed runs are then pure simulation at 1 kHz servo rate.

Run: ``python benchmarks/bench_sim.py``
"""

import time

import numpy as np

import pathlearn as pl


def _timings(run, repeats: int) -> np.ndarray:
    """(repeats,) s, wall time of each call of ``run()``."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return np.array(times)


def main(duration: float = 10.0, repeats: int = 5) -> None:
    t0 = time.perf_counter()
    robot = pl.sim.ManutecR3()
    robot.execute(np.tile(robot.home, (3, 1)))
    warm_up = time.perf_counter() - t0

    t = np.arange(int(round(duration / robot.dt)) + 1) * robot.dt
    phase = np.linspace(0.0, np.pi, 6)
    commands = robot.home + 0.3 * np.sin(2 * np.pi * 0.3 * t[:, None] + phase) * (1 - np.cos(2 * np.pi * t[:, None] / duration)) / 2
    times = _timings(lambda: robot.execute(commands), repeats)
    best = times.min()
    steps = (len(t) - 1) * robot.parameters.substeps
    print(f"warm-up (JIT compile or cache load): {warm_up:.2f} s")
    print(f"{duration:g} s six-axis run, {steps} servo steps: best {best * 1e3:.1f} ms, median {np.median(times) * 1e3:.1f} ms")
    print(f"real-time factor: {duration / best:.0f}x ({best / steps * 1e6:.2f} us per 1 ms servo step)")

    # contour tracking through the compliant wrist sensor: the contact force acts every servo step
    contour = pl.contact.Contour.irregular(robot.kinematics.position(robot.home))
    contact = pl.contact.ContourContact(contour)
    touching = pl.sim.ManutecR3(contact=contact)
    q_des = pl.paths.to_joints(pl.contact.tracking_path(contact, 0.1), touching.kinematics, q0=touching.home)
    touching.execute(q_des[:3])
    span = (len(q_des) - 1) * robot.dt
    steps = (len(q_des) - 1) * robot.parameters.substeps
    for label, r in (("without contact", robot), ("with contact", touching)):
        best = _timings(lambda r=r: r.execute(q_des), repeats).min()
        print(
            f"{span:.2f} s contour tracking at 100 mm/s {label}: best {best * 1e3:.1f} ms, real-time factor {span / best:.0f}x ({best / steps * 1e6:.2f} us per servo step)"
        )

    # one command cycle at a time: the median wall time of step() at 4 ms (4 servo periods)
    fast = pl.sim.ManutecR3(dt=0.004)
    u = fast.home + 0.3 * np.sin(2 * np.pi * 0.3 * np.arange(2501)[:, None] * fast.dt + phase) * (1 - np.cos(2 * np.pi * np.arange(2501)[:, None] / 2500)) / 2
    fast.stepper(u[0]).step(u[0])  # warm-up
    stepper = fast.stepper(u[0])
    cost = np.empty(len(u) - 1)
    for k in range(len(u) - 1):
        start = time.perf_counter()
        stepper.step(u[k])
        cost[k] = time.perf_counter() - start
    print(f"stepper.step() at dt = 4 ms: median {np.median(cost) * 1e6:.1f} us, 99th percentile {np.percentile(cost, 99) * 1e6:.1f} us per 4 ms cycle")


if __name__ == "__main__":
    main()
