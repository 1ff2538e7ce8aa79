"""Study files: the axes of a grid of learn-and-evaluate jobs, and the jobs they make.

::

    [study]
    name = "payloads and speeds"        # optional; default the file's name without .toml
    methods = ["eq4", "ours", "learn"]  # eq. (4) as the paper, the project's feedforward, learning each path

    [robot]                             # the simulated Manutec r3; each key one value or a list (an axis)
    payload = [5.0, 15.0, 25.0]         # kg (default 15)
    dt = 0.008                          # s, the command period, a multiple of 1 ms (default 0.008)
    seed = [0, 1]                       # of the identification excitation and the noise (default 0)

    [learning]
    iterations = 20                     # of the training path and of "learn" (default 20)
    period = 0.016                      # s, the models' period, a multiple of every dt (default 0.016)

    [training]                          # the one path eq4 and ours are trained on (default as shown)
    shape = "paper"                     # Table 2's first path (the demo's), or a path as in [[paths]]
    speed = 0.5                         # m/s

    [[paths]]                           # a family of paths; size, speed, region and plane may be lists
    shape = "circle"                    # "circle", "rectangle" (height 2/3 of its width) or "line"
    size = 0.15                         # m: the radius, the width, the length
    speed = [0.1, 0.2, 0.3, 0.4, 0.5]   # m/s
    region = ["centre", "left"]         # a name of REGIONS (default "centre") or a centre [x, y, z] in m
    plane = "horizontal"                # "horizontal" (xy), "vertical" (yz) or "xz" (default horizontal)
    orientation = "downside"            # optional: "downside" or "upside"; default the region's

    [measure]
    errors = ["encoder", "true"]        # the motor encoders' view, the true link-side errors (default both)
    metrics = ["pose", "path", "trailing"]  # mean Cartesian errors in mm (default all three)

:func:`read_spec` reads and checks a file, or the dict it holds (``tomllib.load``'s result),
into a :class:`Study`; its :attr:`Study.jobs` are the grid, one small dict per job (no arrays),
in a fixed order: robot axes (payload, dt, seed), then the paths in file order with their axes
(size, region, plane, speed), then the method. A key or section not listed here is an error;
every error names the key (``[robot].payload``, ``[[paths]][2].size``, paths counted from 1)
and, for a file, the file. :func:`job_key` is a job's identity in a results folder.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError
from ..io._toml import load_toml

__all__ = ["METHODS", "REGIONS", "SECTIONS", "SHAPES", "Study", "job_key", "read_spec"]

#: The methods a study compares: eq. (4) as the paper (``Feedforward(n_w=7)``), the project's
#: general feedforward (``Feedforward(**pathlearn.reports.demo.OURS)``), both trained on the one
#: ``[training]`` path, and learning the commands of each path itself (``pl.learn_path``).
METHODS = ("eq4", "ours", "learn")
#: The shapes of ``[[paths]]``; ``[training]`` may also be ``"paper"``.
SHAPES = ("circle", "rectangle", "line")
#: Named workspace regions of the r3: centre (m) and the tool orientation there. ``centre`` is
#: Table 1's circle centre; the others are near places of the suite (``reports.generalization``).
#: Each takes a circle of 150 mm radius, a 300 mm rectangle and a 400 mm line in every plane at
#: 100-500 mm/s within the r3's limits (larger ones may not fit: such a job records the error).
REGIONS: dict[str, tuple[tuple[float, float, float], str]] = {
    "centre": ((0.8, 0.0, 0.8), "downside"),
    "front": ((1.0, 0.0, 0.9), "downside"),
    "left": ((0.6, 0.5, 0.9), "downside"),
    "right": ((0.75, -0.45, 0.75), "downside"),
    "low": ((1.0, 0.0, 0.6), "downside"),
    "high": ((1.0, 0.0, 1.7), "upside"),
}
PLANES = ("horizontal", "vertical", "xz")
ORIENTATIONS = ("downside", "upside")
ERRORS = ("encoder", "true")
METRICS = ("pose", "path", "trailing")
#: The sections of a study file and their keys.
SECTIONS = {
    "study": ("name", "methods"),
    "robot": ("payload", "dt", "seed"),
    "learning": ("iterations", "period"),
    "training": ("shape", "size", "speed", "region", "plane", "orientation"),
    "paths": ("shape", "size", "speed", "region", "plane", "orientation"),
    "measure": ("errors", "metrics"),
}
#: The training path of the demo: Table 2's first path (a horizontal and a vertical circle,
#: gripper upside) at 500 mm/s.
PAPER_TRAINING = {"shape": "paper", "speed_m_s": 0.5}
#: Changes with the layout of a job or of its row, so that older results are not taken for new ones.
FORMAT = 1


@dataclass(frozen=True, eq=False)
class Study:
    """A checked study (:func:`read_spec`).

    Attributes
    ----------
    name : str
    methods : tuple of str, of :data:`METHODS`
    robots : tuple of dict, ``{"payload_kg", "dt_s", "seed"}`` each, the product of ``[robot]``'s axes
    learning : dict, ``{"iterations", "period_s"}``
    training : dict, the training path (``{"shape": "paper", "speed_m_s"}`` or a path as in :attr:`paths`)
    paths : tuple of dict, every path of ``[[paths]]`` with its axes expanded: ``name``, ``shape``,
        ``size_m``, ``region``, ``centre_m`` (3,), ``plane``, ``orientation``, ``speed_m_s``
    measure : dict, ``{"errors", "metrics"}`` lists
    source : Path or None, the file read
    """

    name: str
    methods: tuple[str, ...]
    robots: tuple[dict, ...]
    learning: dict
    training: dict
    paths: tuple[dict, ...]
    measure: dict
    source: Path | None = None

    @property
    def jobs(self) -> list[dict]:
        """The grid, one dict per job: ``robot``, ``learning``, ``path``, ``method``, ``measure``
        and, for eq4 and ours, ``training``; in the order of the module's docstring."""
        out = []
        for robot, path, method in itertools.product(self.robots, self.paths, self.methods):
            job = {"robot": robot, "learning": self.learning, "path": path, "method": method, "measure": self.measure}
            if method != "learn":
                job["training"] = self.training
            out.append(json.loads(json.dumps(job)))  # a deep copy: jobs share nothing
        return out

    def describe(self) -> dict[str, str]:
        """The axes in words, for the summary: ``{"payload": "5, 15 kg", ...}``."""
        values = {k: sorted({r[k] for r in self.robots}) for k in ("payload_kg", "dt_s", "seed")}
        return {
            "methods": ", ".join(self.methods),
            "payload": ", ".join(f"{v:g}" for v in values["payload_kg"]) + " kg",
            "command period": ", ".join(f"{v * 1e3:g}" for v in values["dt_s"]) + " ms",
            "seeds": ", ".join(str(v) for v in values["seed"]),
            "paths": f"{len({p['name'] for p in self.paths})} ({', '.join(sorted({p['shape'] for p in self.paths}))})",
            "speeds": ", ".join(f"{v * 1e3:g}" for v in sorted({p["speed_m_s"] for p in self.paths})) + " mm/s",
            "training path": path_name(self.training) + f" at {self.training['speed_m_s'] * 1e3:g} mm/s",
            "learning": f"{self.learning['iterations']} iterations, models every {self.learning['period_s'] * 1e3:g} ms",
        }


def job_key(job: Mapping[str, Any]) -> str:
    """A job's identity (16 hex digits): a hash of its spec (its canonical JSON) and :data:`FORMAT`.

    The same axes, training, learning and measures give the same key, whatever the order of the
    file or the rest of the grid; a results folder keeps one row per key.
    """
    text = json.dumps({"format": FORMAT, "job": job}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def path_name(path: Mapping[str, Any]) -> str:
    """``"circle r 150 mm horizontal, centre"``, ``"Table 2's first path"``: a path without its speed."""
    if path["shape"] == "paper":
        return "Table 2's first path"
    size = {"circle": "r ", "rectangle": "", "line": ""}[path["shape"]] + f"{path['size_m'] * 1e3:g} mm"
    if path["shape"] == "rectangle":
        size = f"{path['size_m'] * 1e3:g}x{path['size_m'] * 2e3 / 3:.0f} mm"
    where = path["region"] if path["region"] in REGIONS else "(" + ", ".join(f"{v:g}" for v in path["centre_m"]) + ") m"
    upside = ", upside" if path["orientation"] == "upside" and REGIONS.get(path["region"], (None, "downside"))[1] != "upside" else ""
    return f"{path['shape']} {size} {path['plane']}, {where}{upside}"


class _Reader:
    """Checks of one study file (or dict); every error a FormatError naming ``where`` and the key."""

    def __init__(self, where: str):
        self.where = where

    def error(self, key: str, message: str) -> FormatError:
        return FormatError(f"{self.where}: {key}: {message}")

    def section(self, data: Mapping, name: str) -> dict:
        value = data.get(name, {})
        if not isinstance(value, Mapping):
            raise self.error(f"[{name}]", f"expected a table of keys, got {value!r}")
        unknown = [k for k in value if k not in SECTIONS[name]]
        if unknown:
            raise self.error(f"[{name}].{unknown[0]}", f"unknown key; [{name}] has {', '.join(SECTIONS[name])}")
        return dict(value)

    def axis(self, key: str, value, check) -> list:
        """``value`` as a list of checked values (one value is a list of one); no repeats."""
        values = value if isinstance(value, list) else [value]
        if not values:
            raise self.error(key, "expected a value or a non-empty list, got []")
        out = []
        for i, v in enumerate(values):
            try:
                out.append(check(v))
            except ValueError as exc:
                item = f" (item {i + 1})" if isinstance(value, list) else ""
                raise self.error(key, f"{exc}{item}") from None
        for a, b in itertools.combinations(out, 2):
            if a == b:
                raise self.error(key, f"{a!r} is listed twice")
        return out

    def one(self, key: str, value, check):
        if isinstance(value, list):
            raise self.error(key, f"expected one value, not a list, got {value!r}")
        try:
            return check(value)
        except ValueError as exc:
            raise self.error(key, str(exc)) from None


def _number(unit: str, *, minimum: float = 0.0, allow_zero: bool = False):
    def check(v) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < minimum or (v == minimum and not allow_zero):
            bound = f">= {minimum:g}" if allow_zero else f"> {minimum:g}"
            raise ValueError(f"expected a number {bound} {unit}, got {v!r}".replace("  ", " "))
        return float(v)

    return check


def _integer(minimum: int, what: str):
    def check(v) -> int:
        if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
            raise ValueError(f"expected {what}, an integer >= {minimum}, got {v!r}")
        return int(v)

    return check


def _choice(options, what: str = ""):
    def check(v) -> str:
        if v not in options:
            raise ValueError(f"expected {what}one of {', '.join(map(repr, options))}, got {v!r}")
        return v

    return check


def _dt(v) -> float:
    from ..sim.parameters import ManutecR3Parameters

    dt = _number("s")(v)
    try:
        ManutecR3Parameters(dt=dt)
    except ValueError as exc:
        raise ValueError(str(exc).partition(": ")[2]) from None
    return dt


def _region(v) -> str | tuple[float, ...]:
    if isinstance(v, str):
        return _choice(tuple(REGIONS), "a region name ")(v)
    if isinstance(v, list) and len(v) == 3 and all(not isinstance(x, bool) and isinstance(x, (int, float)) and np.isfinite(x) for x in v):
        return tuple(float(x) for x in v)
    raise ValueError(f"expected a region name ({', '.join(REGIONS)}) or a centre [x, y, z] in m, got {v!r}")


def _regions(reader: _Reader, key: str, value) -> list:
    # a list of three numbers is one centre, not three regions
    if isinstance(value, list) and len(value) == 3 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
        value = [value]
    return reader.axis(key, value, _region)


def _path_family(reader: _Reader, table: Mapping, key: str, *, training: bool) -> list[dict]:
    """The paths of one ``[[paths]]`` table (or of ``[training]``, whose keys are single values)."""
    shapes = (*SHAPES, "paper") if training else SHAPES
    section = "training" if training else "paths"
    unknown = [k for k in table if k not in SECTIONS[section]]
    if unknown:
        raise reader.error(f"{key}.{unknown[0]}", f"unknown key; {key} has {', '.join(SECTIONS[section])}")
    if "shape" not in table:
        if not training:
            raise reader.error(f"{key}.shape", f"missing; expected one of {', '.join(map(repr, shapes))}")
    shape = reader.one(f"{key}.shape", table.get("shape", "paper"), _choice(shapes))
    speed = _number("m/s")
    if shape == "paper":
        extra = [k for k in table if k not in ("shape", "speed")]
        if extra:
            raise reader.error(f"{key}.{extra[0]}", "not with shape = 'paper' (Table 2's first path has its own place and size)")
        return [{"shape": "paper", "speed_m_s": reader.one(f"{key}.speed", table.get("speed", PAPER_TRAINING["speed_m_s"]), speed)}]
    if "size" not in table or "speed" not in table:
        missing = "size" if "size" not in table else "speed"
        raise reader.error(f"{key}.{missing}", "missing; expected " + ("a size in m (radius, width or length)" if missing == "size" else "a speed in m/s"))
    get = reader.one if training else reader.axis
    sizes = get(f"{key}.size", table["size"], _number("m"))
    speeds = get(f"{key}.speed", table["speed"], speed)
    planes = get(f"{key}.plane", table.get("plane", "horizontal"), _choice(PLANES))
    if training:
        regions = [reader.one(f"{key}.region", table.get("region", "centre"), _region)]
        sizes, speeds, planes = [sizes], [speeds], [planes]
    else:
        regions = _regions(reader, f"{key}.region", table.get("region", "centre"))
    orientation = None if "orientation" not in table else reader.one(f"{key}.orientation", table["orientation"], _choice(ORIENTATIONS))
    out = []
    for size, region, plane, v in itertools.product(sizes, regions, planes, speeds):
        centre, own = REGIONS[region] if isinstance(region, str) else (region, "downside")
        name = "[" + ", ".join(f"{x:g}" for x in region) + "]" if not isinstance(region, str) else region
        path = {"shape": shape, "size_m": size, "region": name, "centre_m": list(centre), "plane": plane, "orientation": orientation or own, "speed_m_s": v}
        out.append({"name": path_name(path), **path})
    return out


def read_spec(spec) -> Study:
    """Read and check a study (layout in the module's docstring).

    Parameters
    ----------
    spec : str or path of a TOML file, or the dict such a file holds (``tomllib.load``'s result),
        or a :class:`Study` (returned as it is)

    Returns
    -------
    Study

    Raises
    ------
    FileNotFoundError
        No such file.
    FormatError
        Anything wrong in the study, naming the file (or ``spec`` for a dict) and the key: not
        TOML, unknown sections or keys, a missing ``[[paths]]``, wrong types or values (a
        payload below 0 kg, a ``dt`` that is not a multiple of 1 ms, a learning period that is
        not a multiple of every ``dt``, an unknown method, shape, plane or region), a value
        listed twice in an axis.
    """
    if isinstance(spec, Study):
        return spec
    source: Path | None = None
    if isinstance(spec, (str, os.PathLike)):
        source = Path(spec)
        data = load_toml(source, name="spec")
        reader = _Reader(str(source))
    elif isinstance(spec, Mapping):
        data = dict(spec)
        reader = _Reader("spec")
    else:
        raise TypeError(f"spec: expected a study file (str or path) or the dict it holds, got {type(spec).__name__}")
    unknown = [name for name in data if name not in SECTIONS]
    if unknown:
        raise reader.error(f"[{unknown[0]}]", f"unknown section (or a key outside any section); a study has {', '.join(f'[{s}]' for s in SECTIONS)}")

    study = reader.section(data, "study")
    default_name = source.stem if source is not None else "study"
    name = reader.one("[study].name", study.get("name", default_name), _text)
    methods = reader.axis("[study].methods", study.get("methods", list(METHODS)), _choice(METHODS, "a method "))

    robot = reader.section(data, "robot")
    payloads = reader.axis("[robot].payload", robot.get("payload", 15.0), _number("kg", allow_zero=True))
    dts = reader.axis("[robot].dt", robot.get("dt", 0.008), _dt)
    seeds = reader.axis("[robot].seed", robot.get("seed", 0), _integer(0, "a seed"))

    learning_section = reader.section(data, "learning")
    iterations = reader.one("[learning].iterations", learning_section.get("iterations", 20), _integer(1, "a number of iterations"))
    period = reader.one("[learning].period", learning_section.get("period", 0.016), _number("s"))
    for dt in dts:
        stride = round(period / dt)
        if stride < 1 or abs(stride * dt - period) > 1e-9 * period:
            raise reader.error("[learning].period", f"expected a multiple of every [robot].dt, got {period:g} s with dt = {dt:g} s")

    training_table = reader.section(data, "training")
    training = _path_family(reader, training_table, "[training]", training=True)[0] if training_table else dict(PAPER_TRAINING)
    if training["shape"] != "paper":
        training.pop("name")

    tables = data.get("paths")
    if tables is None or tables == []:
        raise reader.error("[[paths]]", "missing; a study needs at least one [[paths]] table (shape, size, speed)")
    if not isinstance(tables, list) or not all(isinstance(t, Mapping) for t in tables):
        raise reader.error("[[paths]]", f"expected tables ([[paths]] ...), got {tables!r}")
    paths = [p for i, table in enumerate(tables) for p in _path_family(reader, table, f"[[paths]][{i + 1}]", training=False)]
    seen: dict[str, int] = {}
    for p in paths:
        key = json.dumps(p, sort_keys=True)
        if key in seen:
            raise reader.error("[[paths]]", f"the path {p['name']} at {p['speed_m_s']:g} m/s is listed twice")
        seen[key] = 1

    measure_section = reader.section(data, "measure")
    measure = {
        "errors": reader.axis("[measure].errors", measure_section.get("errors", list(ERRORS)), _choice(ERRORS)),
        "metrics": reader.axis("[measure].metrics", measure_section.get("metrics", list(METRICS)), _choice(METRICS)),
    }
    robots = tuple({"payload_kg": m, "dt_s": dt, "seed": s} for m, dt, s in itertools.product(payloads, dts, seeds))
    return Study(
        name=name,
        methods=tuple(methods),
        robots=robots,
        learning={"iterations": iterations, "period_s": period},
        training=training,
        paths=tuple(paths),
        measure=measure,
        source=source,
    )


def _text(v) -> str:
    if not isinstance(v, str) or not v.strip():
        raise ValueError(f"expected a non-empty str, got {v!r}")
    return v
