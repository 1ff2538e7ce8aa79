"""The ``pathlearn`` command line: a thin layer over the public API.

``main(argv=None) -> int`` so that tests and other programs can call it directly. One module per
verb, each with ``add(subparsers, formatter)`` and ``run(args) -> int``.
"""

from __future__ import annotations

import argparse
import sys

from . import apply, calibration, circle, controller, demo, evaluate, excitation, execute, fit, identify, learn, study

#: Errors that mean bad input (exit 2): a ValueError (FormatError, LimitError, ...) or a file that
#: is missing, exists, or is a folder.
BAD_INPUT = (ValueError, FileNotFoundError, FileExistsError, IsADirectoryError, NotADirectoryError)

#: The verbs, in the order ``--help`` lists them.
VERBS = (circle, controller, demo, excitation, execute, identify, learn, calibration, fit, apply, evaluate, study)


def build_parser() -> argparse.ArgumentParser:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(prog="pathlearn", description=__doc__.splitlines()[0], formatter_class=raw, epilog="example:\n  pathlearn demo --quick")
    sub = parser.add_subparsers(dest="command", required=True)
    for verb in VERBS:
        verb.add(sub, raw)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except BAD_INPUT as exc:  # bad input (FormatError is a ValueError): say what, without a traceback
        print(f"pathlearn: error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        from ..robots.adapter import ControllerError

        if not isinstance(exc, ControllerError):
            raise
        from ._common import robot_terms

        print(f"pathlearn: error: the robot failed: {robot_terms(str(exc))}", file=sys.stderr)  # a failure of the robot, not of the input
        return 1
    except KeyboardInterrupt:
        print("pathlearn: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
