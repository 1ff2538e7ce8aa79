"""``pathlearn identify``: the per-joint model of eq. (1) from a recorded log."""

from __future__ import annotations

import re
import sys
import warnings

from ._common import in_file_terms, log_file, npz_output

EPILOG = """\
The log holds `time, command_1..command_n, measured_1..measured_n` (rad; --degrees for degrees;
--columns for other names, e.g. 'time=t,command=cmd_{},measured=act_{}'); the period comes from
the time column. Writes pl.identify(run.command, run.measured, period=..., n_g=..., n_t=...,
max_n_g=..., max_n_t=...) with JointModels.save. Each joint's dead time n_t (samples of --period)
and taps n_g are chosen by BIC over 0..--max-n-t and 1..--max-n-g (defaults 10 and what the
samples support: n_t + n_g up to half of them), or fixed for every joint by --n-t, --n-g. Joints that chose the top of a search get a warning on stderr.

example:
  pathlearn identify log.csv -o model.npz --period 0.016
"""

#: The orders' flags: (flag, pl.identify's argument (also the attribute of the parsed args), smallest value).
ORDERS = (("--n-g", "n_g", 1), ("--n-t", "n_t", 0), ("--max-n-g", "max_n_g", 1), ("--max-n-t", "max_n_t", 0))
#: pl.identify's argument names as the command line calls them.
FLAGS = {"period": "--period", **{name: flag for flag, name, _ in ORDERS}}


def orders(args) -> dict:
    """The model orders given on the command line as pl.identify's keywords (ValueError naming the flag)."""
    given = {}
    for flag, name, minimum in ORDERS:
        value = getattr(args, name)
        if value is None:
            continue
        if value < minimum:
            raise ValueError(f"{flag}: expected an integer >= {minimum}, got {value}")
        given[name] = value
    for fixed, bound in (("n_g", "max_n_g"), ("n_t", "max_n_t")):
        if fixed in given and bound in given:
            raise ValueError(f"{FLAGS[bound]}: bounds the search of {fixed}, but {FLAGS[fixed]} fixes it; give one of them")
    return given


def in_cli_terms(exc: ValueError, log: str) -> ValueError:
    """pl.identify's error in the command line's terms: its argument as the flag, or the log it is
    about (its ``u`` and ``y`` are the log's commands and measured positions), joints from 1."""
    name, _, rest = str(exc).partition(": ")
    if name in FLAGS:
        return ValueError(f"{FLAGS[name]}: {in_file_terms(rest).replace('multiple of dt = ', 'multiple of the log period ')}")
    failed = re.fullmatch(r"g\[(\d+)\]: tap \d+ is (\S+) \(expected a finite number\)", str(exc))
    if failed:  # the estimate itself is not finite: data far beyond any robot's angles
        j = int(failed.group(1)) + 1
        return ValueError(
            f"{log}: the model of joint {j} could not be estimated (its impulse response came out {failed.group(2)}); "
            f"check that command_{j} and measured_{j} hold angles of the same unit and a plausible size"
        )
    text = in_file_terms(rest if name in ("u", "y") else str(exc))
    if "too few samples for the model order" in text:
        text += "; record a longer log, or search smaller orders (--max-n-t, --max-n-g)"
    return ValueError(f"{log}: {text}")


def top_of_search(model) -> list[str]:
    """One line per order some joints chose at the top of its search (joints counted from 1)."""
    lines = []
    for what, flag, hit, advice in (
        (
            "n_g",
            "--max-n-g",
            [s.at_bound for s in model.selection],
            "their impulse responses may be truncated; identify at a longer --period or with a larger --max-n-g",
        ),
        ("n_t", "--max-n-t", [s.n_t_at_bound for s in model.selection], "their dead times may be longer; search a larger --max-n-t"),
    ):
        joints = [j for j, at_top in enumerate(hit) if at_top]
        if joints:
            top = max(getattr(model.selection[joints[0]], f"{what}_candidates"))
            label = "joint" if len(joints) == 1 else "joints"
            lines.append(f"{label} {', '.join(str(j + 1) for j in joints)} chose {what} = {top}, the top of the search ({flag} {top}): {advice}")
    return lines


def run(args) -> int:
    given = orders(args)
    out = npz_output("-o", args.output, args.force)
    import pathlearn as pl

    log = log_file("log", args.log, degrees=args.degrees, spec=args.columns)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            model = pl.identify(log.command, log.measured, period=args.period, **given)
        except ValueError as exc:
            raise in_cli_terms(exc, args.log) from None
    for warning in caught:  # pl.identify's own top-of-search warnings are told by top_of_search, with the flags
        text = str(warning.message)
        if not text.startswith("identify: joints "):
            print(f"pathlearn: warning: {in_file_terms(' '.join(text.split()))}", file=sys.stderr)
    for line in top_of_search(model):
        print(f"pathlearn: warning: {line}", file=sys.stderr)
    written = model.save(out)
    stride = round(model.dt / log.dt)
    rows = "from every row" if stride == 1 else f"from every {_ordinal(stride)} row"
    print(f"{args.log}: {log.n_samples} rows of {log.n_joints} joints every {log.dt * 1e3:g} ms; model at {model.dt * 1e3:g} ms {rows}")
    for j in range(log.n_joints):
        print(f"  joint {j + 1}: dead time n_t = {model.n_t[j]}, taps n_g = {model.n_g[j]}, residual {model.noise_std[j]:.3g} rad")
    print(f"wrote {written}")
    return 0


def _ordinal(n: int) -> str:
    """``2nd``, ``3rd``, ``4th``, ``11th``, ``21st``, ..."""
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def add(sub, formatter) -> None:
    p = sub.add_parser("identify", help="identify the per-joint model of eq. (1) from a log", formatter_class=formatter, epilog=EPILOG)
    p.add_argument("log", help="the log (.csv, .parquet or .pq)")
    p.add_argument("-o", "--output", required=True, help="the model file to write (.npz appended if missing)")
    p.add_argument("--period", type=float, default=None, help="the model's period, s, a multiple of the log's (default: the log's period)")
    p.add_argument("--n-g", type=int, default=None, metavar="N", help="taps of every joint's impulse response, >= 1 (default: chosen by BIC)")
    p.add_argument("--n-t", type=int, default=None, metavar="N", help="dead time of every joint, samples of --period, >= 0 (default: chosen by BIC)")
    p.add_argument("--max-n-g", type=int, default=None, metavar="N", help="largest n_g searched (default: n_t + n_g up to half the samples)")
    p.add_argument("--max-n-t", type=int, default=None, metavar="N", help="largest n_t searched (default 10)")
    p.add_argument("--degrees", action="store_true", help="the log's angles are in degrees")
    p.add_argument("--columns", default=None, metavar="SPEC", help="the log's column names, e.g. 'time=t,command=cmd_{},measured=act_{}'")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.set_defaults(run=run)
