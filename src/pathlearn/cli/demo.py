"""``pathlearn demo``: the paper's experiments on the simulated robot, tables, report and figures."""

from __future__ import annotations

import time
from pathlib import Path

from ._common import writable

DEMO_EPILOG = """\
OUT may be new, empty, or a folder an earlier demo wrote: the demo writes report.md, eight PNG
figures and the JSON, lists them in OUT/.pathlearn-demo.json, and replaces on later runs only the
files listed there. It never deletes or touches other files; if a file it would write exists and
no demo wrote it (nor the --json file), it stops before any work unless --force is given.

example:
  pathlearn demo --quick --out /tmp/pathlearn-demo --json /tmp/numbers.json
"""


def _output_paths(args) -> tuple[Path, Path]:
    """The demo's output folder and JSON path, checked (and the folders made) before any work.

    Raises ValueError (exit 2) for a folder that cannot be written and for existing files that no
    earlier demo wrote, unless ``--force``.
    """
    from ..reports import output

    out = Path(args.out)
    json_path = Path(args.json) if args.json else out / output.DEFAULT_JSON
    if json_path.is_dir():
        raise ValueError(f"--json: {json_path} is a folder, expected a file name")
    writable("--out", out)
    writable("--json", json_path.parent)
    foreign = [] if args.force else output.foreign_files(out, json_path)
    if json_path in foreign and json_path.parent.resolve() != out.resolve():
        raise ValueError(f"--json: {json_path} exists and was not written by pathlearn demo; use --force to overwrite it")
    if foreign:
        names = ", ".join(p.name for p in foreign)
        raise ValueError(f"--out: {out} holds {names}, not written by pathlearn demo; use --force to overwrite, or another --out")
    for flag, folder in (("--out", out), ("--json", json_path.parent)):
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ValueError(f"{flag}: cannot make {folder}: {exc.strerror}") from None
    return out, json_path


def run(args) -> int:
    start = time.perf_counter()  # runtime_s: the whole demo, from here to the figures written
    out, json_path = _output_paths(args)
    from ..reports import format_beyond_paper, format_beyond_suite, format_table1, format_table2, format_table3, format_true_accuracy, output
    from ..reports.demo import run_demo
    from ..reports.figures import write_figures
    from ..reports.json_layout import demo_json, write_json
    from ..reports.report import write_markdown

    demo = run_demo(seed=args.seed, quick=args.quick, progress=not args.no_progress)
    output.record(out, json_path)
    figures = write_figures(demo, out)
    runtime_s = time.perf_counter() - start
    write_json(demo_json(demo, runtime_s), json_path)
    report = write_markdown(demo, out, runtime_s)
    print(format_table1(demo.table1.table()))
    print()
    print(format_table2([row.table() for row in demo.table2]))
    print()
    print(format_table3(demo.table3.table()))
    beyond = demo.beyond_the_paper.table()
    print()
    print(format_beyond_paper(beyond["paper_paths"]))
    print()
    print(format_beyond_suite(beyond["test_paths"]))
    print()
    print(format_true_accuracy(demo.true_accuracy.table()))
    print(f"\nruntime {runtime_s:.1f} s; wrote {json_path}, {report} and {len(figures)} figures to {out}/")
    return 0


def add(sub, formatter) -> None:
    demo = sub.add_parser(
        "demo", help="run the paper's experiments on the simulated robot and print its tables beside ours", formatter_class=formatter, epilog=DEMO_EPILOG
    )
    demo.add_argument("--out", default="pathlearn-out", help="folder for the report, figures and JSON (default ./pathlearn-out/)")
    demo.add_argument("--json", default=None, help="where to write the JSON with every number (default OUT/results.json)")
    demo.add_argument("--force", action="store_true", help="overwrite files of the demo's names that no earlier demo wrote")
    demo.add_argument("--seed", type=int, default=0, help="seed of the measurement noise and the excitation (default 0)")
    demo.add_argument("--quick", action="store_true", help="a smaller version (5 learning iterations instead of 20)")
    demo.add_argument("--no-progress", action="store_true", help="do not print progress")
    demo.set_defaults(run=run)
