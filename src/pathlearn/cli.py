"""The ``pathlearn`` command line: a thin layer over the public API.

``main(argv=None) -> int`` so that tests and other programs can call it directly.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np


def _circle(args) -> int:
    import pathlearn as pl

    robot = pl.sim.ManutecR3(seed=args.seed)
    centre = robot.kinematics.position(robot.home) + np.array([0.0, args.radius, 0.0])
    path = pl.paths.circle(center=centre, radius=args.radius, speed=args.speed, plane=args.plane, orientation="downside")
    q_des = pl.paths.to_joints(path, robot.kinematics, q0=robot.home, limits=robot.limits)
    run = robot.execute(q_des)
    print(f"{path.name}, centre {np.round(centre, 3).tolist()} m, {path.n_samples} commands every {robot.dt * 1e3:g} ms")
    for label, q in (("encoders (what the robot reports)", run.measured), ("link side (true)", run.true)):
        table = pl.metrics.path_errors(robot.kinematics, q_des, q).table()
        print(f"\nerrors without learning, {label}, mean over the path:")
        for key, value in table.items():
            print(f"  {key:<14} {value:10.3f}")
    return 0


def _demo(args) -> int:
    start = time.perf_counter()  # runtime_s: the whole demo, from here to the figures written
    from .reports import format_table1, format_table2, format_table3
    from .reports.demo import run_demo
    from .reports.figures import write_figures
    from .reports.json_layout import demo_json, write_json
    from .reports.report import write_markdown

    out = Path(args.out)
    json_path = Path(args.json) if args.json else out / "results.json"
    out.mkdir(parents=True, exist_ok=True)
    json_path.parent.mkdir(parents=True, exist_ok=True)
    demo = run_demo(seed=args.seed, quick=args.quick, progress=not args.no_progress)
    figures = write_figures(demo, out)
    runtime_s = time.perf_counter() - start
    write_json(demo_json(demo, runtime_s), json_path)
    report = write_markdown(demo, out, runtime_s)
    print(format_table1(demo.table1.table()))
    print()
    print(format_table2([row.table() for row in demo.table2]))
    print()
    print(format_table3(demo.table3.table()))
    print(f"\nruntime {runtime_s:.1f} s; wrote {json_path}, {report} and {len(figures)} figures to {out}/")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pathlearn", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    circle = sub.add_parser("circle", help="simulate one circle on the simulated Manutec r3 and print its errors")
    circle.add_argument("--speed", type=float, default=0.375, help="path speed, m/s (default 0.375)")
    circle.add_argument("--radius", type=float, default=0.15, help="circle radius, m (default 0.15)")
    circle.add_argument("--plane", default="horizontal", choices=["horizontal", "vertical", "xz"])
    circle.add_argument("--seed", type=int, default=0, help="seed of the simulated measurement noise")
    circle.set_defaults(run=_circle)
    demo = sub.add_parser("demo", help="run the paper's experiments on the simulated robot and print its tables beside ours")
    demo.add_argument("--out", default="pathlearn-out", help="folder for the report, figures and JSON (default ./pathlearn-out/)")
    demo.add_argument("--json", default=None, help="where to write the JSON with every number (default OUT/results.json)")
    demo.add_argument("--seed", type=int, default=0, help="seed of the measurement noise and the excitation (default 0)")
    demo.add_argument("--quick", action="store_true", help="a smaller version (5 learning iterations instead of 20)")
    demo.add_argument("--no-progress", action="store_true", help="do not print progress")
    demo.set_defaults(run=_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except ValueError as exc:  # bad input: say what, without a traceback
        print(f"pathlearn: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
