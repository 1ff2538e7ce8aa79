"""``pathlearn study``: a grid of learn-and-evaluate jobs on a Dask cluster (``pl.study.run``)."""

from __future__ import annotations

import sys
from contextlib import ExitStack
from pathlib import Path

from ._common import writable

STUDY_EPILOG = """\
STUDY is a TOML file of axes (robot payload, dt, seed; paths by shape, size, speed, region;
methods eq4, ours, learn; what to measure): examples/study.toml shows every key. Each job's row
is written into OUT/jobs/ as it finishes; run the same STUDY into the same OUT again and only the
jobs missing there run (failed ones again too). At the end OUT holds results.parquet (one row
per job), summary.md and its figures. Without --scheduler the jobs run on a local Dask cluster of
--workers processes; with it on any running cluster (dask scheduler; dask worker tcp://HOST:8786
on each machine, with pathlearn installed). Exit 0 when every job succeeded, 1 when some failed
(their errors are in the table and the summary), 2 for bad input.

example:
  pathlearn study examples/study.toml --out results --workers 2
"""


def _workers(text: str) -> int:
    import argparse

    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of worker processes >= 1, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a number of worker processes >= 1, got {text!r}")
    return n


def _output(out: Path, force: bool) -> None:
    """Refuse, before any work, an OUT that cannot be written or holds files no study wrote."""
    from ..study.store import MARKER

    writable("--out", out)
    if out.is_dir() and not force and not (out / MARKER).exists():
        foreign = sorted(p.name for p in out.iterdir())
        if foreign:
            shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
            raise ValueError(f"--out: {out} holds {shown}, not written by pathlearn study; use --force to write there anyway, or another --out")


def run(args) -> int:
    import pathlearn.study as study
    from pathlearn.study.store import require

    from ..study.summary import SUMMARY, cell_means

    if args.workers is not None and args.scheduler is not None:
        raise ValueError("--workers: not with --scheduler (the scheduler's cluster has its own workers)")
    if not args.timeout > 0:
        raise ValueError(f"--timeout: expected a number of seconds > 0, got {args.timeout:g}")
    try:
        spec = study.read_spec(args.spec)
    except FileNotFoundError:
        raise FileNotFoundError(f"{args.spec}: no such file" if not Path(args.spec).is_dir() else f"{args.spec}: a folder, not a study file") from None
    out = Path(args.out)
    _output(out, args.force)
    try:
        for module in ("pandas", "pyarrow", "distributed"):
            require(module)
    except ImportError as exc:
        raise ValueError(str(exc)) from None
    with ExitStack() as stack:
        try:
            client = stack.enter_context(study.connect(workers=args.workers, scheduler=args.scheduler, timeout=args.timeout))
        except ValueError as exc:  # "scheduler: cannot connect ...": told as the flag
            raise ValueError(f"--{exc}") from None
        table = study.run(spec, client, out=out, progress=not args.no_progress)
    metric = "pose" if "pose" in spec.measure["metrics"] else spec.measure["metrics"][0]
    source = spec.measure["errors"][0]
    cells = cell_means(table, source, metric)
    print(f"mean {metric} error, {source} [mm], per method, payload and speed (over paths, seeds and periods):")
    print(f"{'method':<8}{'payload [kg]':>14}{'speed [mm/s]':>14}{'jobs':>6}{'with':>12}{'without':>12}{'gain':>9}")
    for r in cells.itertuples():
        print(f"{r.method:<8}{r.payload_kg:>14g}{r.speed_m_s * 1e3:>14g}{r.jobs:>6}{r.with_mm:>12.4f}{r.without_mm:>12.3f}{r.gain:>8.0f}x")
    failed = int(table["error"].notna().sum())
    print(f"\n{len(table)} jobs, {failed} failed; wrote {out / 'results.parquet'}, {out / SUMMARY} and its figures")
    if failed:
        print(f"pathlearn: {failed} of {len(table)} jobs failed; their errors are in the error column and in {out / SUMMARY}", file=sys.stderr)
        return 1
    return 0


def add(sub, formatter) -> None:
    parser = sub.add_parser(
        "study",
        help="run a grid of learn-and-evaluate jobs (payloads, speeds, paths, methods) on a Dask cluster",
        formatter_class=formatter,
        epilog=STUDY_EPILOG,
    )
    parser.add_argument("spec", metavar="STUDY", help="the study file (TOML)")
    parser.add_argument("--out", default="pathlearn-study", help="results folder (default ./pathlearn-study/); a study run again into it resumes")
    parser.add_argument("--scheduler", default=None, help="address of a running Dask scheduler, e.g. tcp://host:8786 (default: a local cluster)")
    parser.add_argument("--workers", type=_workers, default=None, help="worker processes of the local cluster (default one per core)")
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for the --scheduler to answer (default 10)")
    parser.add_argument("--force", action="store_true", help="write into an --out folder that holds files no study wrote")
    parser.add_argument("--no-progress", action="store_true", help="do not print progress")
    parser.set_defaults(run=run)
