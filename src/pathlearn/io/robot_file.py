"""Robot description files: a user's robot in TOML, and the robot it builds.

::

    [robot]
    name = "my-kr16"
    joints = 6
    dt = 0.004                    # s, command period
    units = "deg"                 # of the limits and home: "deg" or "rad"
    home = [0, -90, 90, 0, 45, 0] # optional: the start pose (units above)
    resolution = 1e-5             # optional: rad of one encoder count (always rad), or one per joint
    [limits]
    position_min = [-170, -190, -120, -185, -120, -350]
    position_max = [170, 45, 156, 185, 120, 350]
    speed = [156, 156, 156, 330, 330, 615]            # per second
    acceleration = [600, 600, 600, 1200, 1200, 1800]  # per second squared
    [kinematics]                  # optional: without it, joint-space work only
    urdf = "my-kr16.urdf"         # relative to this file's folder; base_link, tip_link optional
    # or: dh = [[a, alpha, d, theta_offset], ...]  (classical DH, m and rad, one row per joint)
    tool_offset = [0.0, 0.0, 0.2] # m, TCP in the flange frame (default 0, 0, 0)
    [connection]
    kind = "rsi"                  # "sim", "rsi" or "egm"
    port = 49152                  # default 49152 (rsi), 6511 (egm)
    host = "0.0.0.0"              # the local address to bind (default 0.0.0.0)
    sensor_type = "ImFree"        # rsi only: the RSI context's sensor Type (default ImFree)

:func:`read_robot` reads and checks such a file into a :class:`RobotDescription`;
:meth:`RobotDescription.build` makes the robot; :func:`load_robot` does both
(``pl.load_robot``). Required: ``[robot]`` ``joints`` and ``dt``, ``[connection]`` ``kind``,
``units`` whenever limits or a home are given, and for ``rsi``/``egm`` all four limits. Every
other key is optional; a key or section not listed here is an error. Joints are counted from 1 in
the messages, as in the files' columns.

``kind = "sim"`` simulates the Manutec r3 (:class:`pathlearn.sim.ManutecR3`) at the file's
``dt`` (a multiple of 1 ms). Limits given narrow the r3's own (each missing one stays the r3's;
wider ones are refused): the simulator enforces them in ``execute`` and its stepper. A
``[kinematics]`` section must describe the r3 (its forward kinematics is compared with the r3's
on a few configurations, with the file's tool), or give only ``tool_offset``, the r3's tool; the
robot's kinematics is then the r3's with that tool. ``resolution`` is refused (the r3's is its
encoders'); ``home`` moves the r3's home (:class:`ManutecR3WithHome`); ``port`` and ``host`` are
kept for a simulated controller. ``rsi`` and ``egm`` build :class:`pathlearn.robots.KukaRsi` and
:class:`pathlearn.robots.AbbEgm`, not connected.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import as_count, as_vector, check_dt, readonly
from ..errors import FormatError, LimitError
from ..interfaces import JointLimits, PositionControlledRobot
from ..sim.manutec_r3 import ManutecR3
from ..sim.parameters import ManutecR3Parameters
from ._toml import load_toml

__all__ = ["KINDS", "SECTIONS", "ManutecR3WithHome", "RobotDescription", "load_robot", "read_robot"]

#: What ``[connection].kind`` may be.
KINDS = ("sim", "rsi", "egm")
#: The sections of a robot file and their keys.
SECTIONS = {
    "robot": ("name", "joints", "dt", "units", "home", "resolution"),
    "limits": ("position_min", "position_max", "speed", "acceleration"),
    "kinematics": ("urdf", "base_link", "tip_link", "dh", "tool_offset"),
    "connection": ("kind", "port", "host", "sensor_type"),
}
#: Default UDP ports of the real controllers' adapters, and the address they bind.
DEFAULT_PORTS = {"rsi": 49152, "egm": 6511}
DEFAULT_HOST = "0.0.0.0"
DEFAULT_SENSOR_TYPE = "ImFree"
#: m and rad: how far the forward kinematics of a ``kind = "sim"`` file may be from the r3's.
R3_TOLERANCE = 1e-9
#: Where each field of a RobotDescription comes from in a file.
FIELD_KEYS = {
    "name": "[robot].name",
    "joints": "[robot].joints",
    "dt": "[robot].dt",
    "home": "[robot].home",
    "resolution": "[robot].resolution",
    "limits": "[limits]",
    **{f"limits.{key}": f"[limits].{key}" for key in SECTIONS["limits"]},
    "kinematics": "[kinematics]",
    "kind": "[connection].kind",
    "port": "[connection].port",
    "host": "[connection].host",
    "sensor_type": "[connection].sensor_type",
    "source": "the file",
}
_LIMIT_FIELDS = {"position_min": "position_min", "position_max": "position_max", "speed": "speed_max", "acceleration": "acceleration_max"}
_LIMIT_UNITS = {"position_min": "", "position_max": "", "speed": "/s", "acceleration": "/s²"}


class _FieldError(ValueError):
    """A bad field of a RobotDescription; ``field`` says which (a key of :data:`FIELD_KEYS`)."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


class ManutecR3WithHome(ManutecR3):
    """The simulated Manutec r3 with another :attr:`home` (a robot file's ``[robot].home``).

    Parameters
    ----------
    parameters : ManutecR3Parameters, optional
    home : (6,) rad, inside the position limits
    **options : the other arguments of :class:`pathlearn.sim.ManutecR3`
    """

    def __init__(self, parameters: ManutecR3Parameters | None = None, *, home, **options):
        super().__init__(parameters, **options)
        q = as_vector("home", home, size=self.n_joints, item="joint")
        outside = (q < self.limits.position_min) | (q > self.limits.position_max)
        if outside.any():
            j = int(np.argmax(outside))
            raise LimitError(
                f"home: joint {j} is {q[j]:.6g} rad, outside the position limits [{self.limits.position_min[j]:.6g}, {self.limits.position_max[j]:.6g}] rad"
            )
        self._home = readonly(q)

    @property
    def home(self) -> np.ndarray:
        """(6,) rad, the start pose given at construction (a fresh copy)."""
        return np.array(self._home)

    def __repr__(self) -> str:
        inner = super().__repr__().partition("(")[2][:-1]
        return f"{type(self).__name__}({inner}, home=({', '.join(f'{v:.6g}' for v in self._home)}) rad)"


def _angles(value: float, suffix: str = "") -> str:
    return f"{value:.6g} rad{suffix} ({np.degrees(value):.6g} deg{suffix})"


@dataclass(frozen=True, eq=False)
class RobotDescription:
    """A robot as a robot file describes it (:func:`read_robot`); :meth:`build` makes it.

    All angles in radians, whatever the file's ``units``. Constructed directly, it checks its
    fields as :func:`read_robot` checks a file (errors name the field).

    Attributes
    ----------
    name : str
    joints : int
    dt : float s, the command period
    limits : JointLimits, rad; for ``kind = "sim"`` the r3's, narrowed by the file's
    kind : "sim", "rsi" or "egm"
    kinematics : the robot's kinematics (``pathlearn.kinematics.from_dh`` / ``from_urdf``, or the
        r3's for a sim file with ``[kinematics]``), or None
    port : int or None (a sim file without one)
    host : str or None (a sim file without one)
    sensor_type : str or None (RSI only)
    home : (joints,) rad or None
    resolution : (joints,) rad or None (unknown; the adapters then take 0)
    source : pathlib.Path or None, the file read
    """

    name: str
    joints: int
    dt: float
    limits: JointLimits
    kind: str
    kinematics: object | None = None
    port: int | None = None
    host: str | None = None
    sensor_type: str | None = None
    home: np.ndarray | None = None
    resolution: np.ndarray | None = None
    source: Path | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise _FieldError("name", f"expected a non-empty str, got {self.name!r}")
        if self.kind not in KINDS:
            raise _FieldError("kind", f"expected one of {', '.join(map(repr, KINDS))}, got {self.kind!r}")
        try:
            n = as_count("joints", self.joints, minimum=1)
            dt = check_dt("dt", self.dt)
        except ValueError as exc:
            field, _, message = str(exc).partition(": ")
            raise _FieldError(field, message) from None
        object.__setattr__(self, "joints", n)
        object.__setattr__(self, "dt", dt)
        if not isinstance(self.limits, JointLimits):
            raise TypeError(f"limits: expected a pathlearn.JointLimits, got {type(self.limits).__name__}")
        if self.limits.n_joints != n:
            raise _FieldError("limits", f"expected limits of {n} joints (joints), got {self.limits.n_joints}")
        if self.source is not None:
            object.__setattr__(self, "source", Path(self.source))
        for field in ("home", "resolution"):
            value = getattr(self, field)
            if value is not None:
                try:
                    object.__setattr__(self, field, readonly(as_vector(field, value, size=n, item="joint")))
                except ValueError as exc:
                    raise _FieldError(field, str(exc).partition(": ")[2]) from None
        if self.resolution is not None and np.any(self.resolution < 0):
            raise _FieldError("resolution", f"expected values >= 0 (rad of one encoder count), got {self.resolution.tolist()}")
        if self.home is not None:
            lo, hi = self.limits.position_min, self.limits.position_max
            outside = (self.home < lo - 1e-12) | (self.home > hi + 1e-12)
            if outside.any():
                j = int(np.argmax(outside))
                raise _FieldError("home", f"joint {j + 1} is {_angles(self.home[j])}, outside the position limits [{_angles(lo[j])}, {_angles(hi[j])}]")
        self._check_connection()
        if self.kind == "sim":
            self._check_sim()
        elif self.kinematics is not None:
            self._check_kinematics()
        if self.kind != "sim":
            self._make()  # the adapters' own checks (dt, joints, port, sensor type), nothing bound

    def _check_connection(self) -> None:
        if self.port is not None:
            if isinstance(self.port, bool) or not isinstance(self.port, (int, np.integer)) or not 0 <= self.port <= 65535:
                raise _FieldError("port", f"expected a UDP port, an integer 0..65535, got {self.port!r}")
            object.__setattr__(self, "port", int(self.port))
        elif self.kind in DEFAULT_PORTS:
            object.__setattr__(self, "port", DEFAULT_PORTS[self.kind])
        if self.host is not None and (not isinstance(self.host, str) or not self.host):
            raise _FieldError("host", f"expected an address as a str, got {self.host!r}")
        if self.host is None and self.kind != "sim":
            object.__setattr__(self, "host", DEFAULT_HOST)
        if self.sensor_type is not None and self.kind != "rsi":
            raise _FieldError("sensor_type", f"only for kind = 'rsi' (the RSI context's sensor Type), got it with kind = {self.kind!r}")
        if self.sensor_type is None and self.kind == "rsi":
            object.__setattr__(self, "sensor_type", DEFAULT_SENSOR_TYPE)

    def _parameters(self) -> ManutecR3Parameters:
        limits = self.limits
        return ManutecR3Parameters(
            dt=self.dt,
            position_min=limits.position_min,
            position_max=limits.position_max,
            speed_max=limits.speed,
            acceleration_max=limits.acceleration,
        )

    def _check_sim(self) -> None:
        if self.joints != 6:
            raise _FieldError("joints", f"kind = 'sim' simulates the six-axis Manutec r3, expected 6, got {self.joints}")
        if self.resolution is not None:
            raise _FieldError("resolution", "kind = 'sim': the simulated r3's resolution is that of its encoders; leave resolution out")
        try:
            ManutecR3Parameters(dt=self.dt)
        except ValueError as exc:
            raise _FieldError("dt", f"kind = 'sim': {str(exc).partition(': ')[2]}") from None
        r3 = ManutecR3Parameters()
        own = {"position_min": r3.position_min, "position_max": r3.position_max, "speed": r3.speed_max, "acceleration": r3.acceleration_max}
        for key, bound in own.items():
            value = getattr(self.limits, key)
            lower = key == "position_min"
            wider = value < bound - 1e-12 if lower else value > bound + 1e-12
            if wider.any():
                j = int(np.argmax(wider))
                unit = _LIMIT_UNITS[key]
                word = "below" if lower else "above"
                raise _FieldError(
                    f"limits.{key}",
                    f"joint {j + 1} is {_angles(value[j], unit)}, {word} the simulated r3's {_angles(bound[j], unit)}; "
                    "kind = 'sim' may narrow the r3's limits, not widen them",
                )
        if self.kinematics is not None:
            tool = getattr(self.kinematics, "tool_offset", None)
            if tool is None:
                raise _FieldError("kinematics", f"expected a kinematics with a tool_offset (m), got a {type(self.kinematics).__name__} without")
            from ..kinematics import MANUTEC_R3_HOME, manutec_r3_kinematics

            r3_kinematics = manutec_r3_kinematics(tool_offset=tool)
            rng = np.random.default_rng(0)
            q = np.vstack([np.zeros(6), MANUTEC_R3_HOME, rng.uniform(r3.position_min, r3.position_max, size=(6, 6))])
            try:
                p, R = self.kinematics.forward(q)  # type: ignore[attr-defined]
            except Exception as exc:  # noqa: BLE001  (any kinematics object: say what failed)
                raise _FieldError("kinematics", f"its forward kinematics failed on 6 joint angles ({type(exc).__name__}: {exc})") from None
            p_r3, R_r3 = r3_kinematics.forward(q)
            dp = np.linalg.norm(np.asarray(p) - p_r3, axis=1)
            dR = np.abs(np.asarray(R) - R_r3).max(axis=(1, 2))
            bad = (dp > R3_TOLERANCE) | (dR > R3_TOLERANCE)
            if bad.any():
                k = int(np.argmax(bad))
                differs = (
                    f"its TCP is at {np.round(p[k], 6).tolist()} m, the r3's at {np.round(p_r3[k], 6).tolist()} m"
                    if dp[k] > R3_TOLERANCE
                    else f"its tool axes differ from the r3's by {dR[k]:.3g}"
                )
                raise _FieldError(
                    "kinematics",
                    f"with kind = 'sim' it must describe the simulated Manutec r3, but at q = {np.round(q[k], 4).tolist()} rad {differs} "
                    f"(tool_offset {np.round(np.asarray(tool, dtype=float), 6).tolist()} m); leave it out, give only tool_offset, or describe the r3 "
                    "(pathlearn.kinematics.MANUTEC_R3_DH)",
                )

    def _check_kinematics(self) -> None:
        try:
            self.kinematics.forward(np.zeros(self.joints))  # type: ignore[attr-defined]
        except Exception as exc:  # noqa: BLE001
            raise _FieldError("kinematics", f"its forward kinematics failed on {self.joints} joint angles (joints) ({type(exc).__name__}: {exc})") from None

    def _make(self) -> PositionControlledRobot:
        if self.kind == "sim":
            from ..kinematics import DEFAULT_TOOL_OFFSET

            tool = DEFAULT_TOOL_OFFSET if self.kinematics is None else self.kinematics.tool_offset  # type: ignore[attr-defined]
            if self.home is None:
                return ManutecR3(self._parameters(), tool_offset=tool)
            return ManutecR3WithHome(self._parameters(), home=self.home, tool_offset=tool)
        from ..robots import AbbEgm, KukaRsi

        options = {
            "host": self.host,
            "resolution": 0.0 if self.resolution is None else self.resolution,
            "home": self.home,
            "kinematics": self.kinematics,
        }
        try:
            if self.kind == "rsi":
                return KukaRsi(self.port, self.dt, self.limits, sensor_type=self.sensor_type, **options)  # type: ignore[arg-type]
            return AbbEgm(self.port, self.dt, self.limits, **options)  # type: ignore[arg-type]
        except (TypeError, ValueError) as exc:
            argument, _, message = str(exc).partition(": ")
            field = argument if argument in FIELD_KEYS else "kind"
            raise _FieldError(field, message if field != "kind" else f"kind = {self.kind!r}: {exc}") from None

    def build(self) -> PositionControlledRobot:
        """The robot: a :class:`pathlearn.sim.ManutecR3` (or :class:`ManutecR3WithHome` when a
        home is given) for ``kind = "sim"``, a :class:`pathlearn.robots.KukaRsi` or
        :class:`pathlearn.robots.AbbEgm` (not connected: ``with robot:`` or ``robot.connect()``)
        for ``"rsi"`` and ``"egm"``. Each call makes a new one."""
        return self._make()


class _File:
    """The parsed TOML of one robot file, read key by key; errors name the file and the key."""

    def __init__(self, path: Path, data: dict):
        self.path = path
        self.data = data

    def error(self, key: str, message: str) -> FormatError:
        return FormatError(f"{self.path}: {key}: {message}")

    def section(self, name: str, *, required: bool) -> dict | None:
        if name not in self.data:
            if required:
                raise FormatError(f"{self.path}: [{name}]: missing; expected a [{name}] section with {', '.join(SECTIONS[name])}")
            return None
        value = self.data[name]
        if not isinstance(value, dict):
            raise FormatError(f"{self.path}: [{name}]: expected a section (table) [{name}], got {_shown(value)}")
        unknown = [key for key in value if key not in SECTIONS[name]]
        if unknown:
            raise FormatError(f"{self.path}: [{name}].{unknown[0]}: unknown key; [{name}] takes {', '.join(SECTIONS[name])}")
        return value

    def integer(self, section: dict, key: str, name: str, *, minimum: int, maximum: int | None = None) -> int:
        value = section[name]
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum or (maximum is not None and value > maximum):
            span = f"{minimum}..{maximum}" if maximum is not None else f">= {minimum}"
            raise self.error(key, f"expected an integer {span}, got {_shown(value)}")
        return value

    def number(self, section: dict, key: str, name: str, unit: str) -> float:
        value = section[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) or value <= 0:
            raise self.error(key, f"expected a positive number ({unit}), got {_shown(value)}")
        return float(value)

    def string(self, section: dict, key: str, name: str, choices: tuple[str, ...] | None = None) -> str:
        value = section[name]
        if choices is not None and value not in choices:
            raise self.error(key, f"expected one of {', '.join(map(repr, choices))}, got {_shown(value)}")
        if not isinstance(value, str) or not value.strip():
            raise self.error(key, f"expected a non-empty string, got {_shown(value)}")
        return value

    def vector(self, section: dict, key: str, name: str, size: int, unit: str, *, what: str = "joint", scalar: bool = False) -> np.ndarray:
        value = section[name]
        expected = f"{size} numbers ({unit}), one per {what}" + (", or one number for all" if scalar else "")
        if scalar and not isinstance(value, (list, bool)) and isinstance(value, (int, float)):
            value = [value] * size
        if not isinstance(value, list):
            raise self.error(key, f"expected {expected}, got {_shown(value)}")
        if len(value) != size:
            raise self.error(key, f"expected {expected}, got {len(value)} values")
        for i, item in enumerate(value):
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise self.error(key, f"expected {expected}, but {what} {i + 1} is {_shown(item)}")
            if not np.isfinite(item):
                raise self.error(key, f"{what} {i + 1} is {item}, expected a finite number ({unit})")
        return np.array(value, dtype=np.float64)


def _shown(value) -> str:
    """A TOML value for a message: its type and itself, e.g. ``a string '6'``."""
    kinds = {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array", dict: "a table"}
    word = next((w for t, w in kinds.items() if type(value) is t), f"a {type(value).__name__}")
    text = repr(value)
    return f"{word} {text if len(text) <= 60 else text[:57] + '...'}"


def read_robot(path) -> RobotDescription:
    """Read and check a robot description file (TOML; layout in the module's docstring).

    Parameters
    ----------
    path : str or path

    Returns
    -------
    RobotDescription, every angle in rad; ``source`` the file

    Raises
    ------
    FileNotFoundError
        No such file (also a missing ``urdf`` file, as a FormatError naming the key).
    FormatError
        Anything wrong in the file, naming the file, the key (``[limits].speed``) and what was
        expected against what came: not TOML, unknown sections or keys (listing the allowed),
        missing required keys, wrong types, shapes or units, a limit or home out of range, a
        ``kind = "sim"`` file whose limits widen the r3's or whose kinematics are not the r3's,
        a ``dt`` or port its controller cannot take, kinematics that cannot be built.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path: expected a file name (str or path), got {type(path).__name__}")
    source = Path(path)
    data = load_toml(source, name="path")
    f = _File(source, data)
    unknown = [name for name in data if name not in SECTIONS]
    if unknown:
        raise FormatError(f"{source}: [{unknown[0]}]: unknown section (or a key outside any section); a robot file has {', '.join(f'[{s}]' for s in SECTIONS)}")
    robot = f.section("robot", required=True) or {}
    connection = f.section("connection", required=True) or {}
    limits_section = f.section("limits", required=False)
    kinematics_section = f.section("kinematics", required=False)
    for section, name, key in ((robot, "joints", "[robot].joints"), (robot, "dt", "[robot].dt"), (connection, "kind", "[connection].kind")):
        if name not in section:
            raise f.error(key, "missing (required)")
    kind = f.string(connection, "[connection].kind", "kind", KINDS)
    joints = f.integer(robot, "[robot].joints", "joints", minimum=1)
    dt = f.number(robot, "[robot].dt", "dt", "s")
    name = f.string(robot, "[robot].name", "name") if "name" in robot else source.stem
    angular = [key for key, present in (("[limits]", limits_section is not None), ("[robot].home", "home" in robot)) if present]
    if "units" in robot:
        units = f.string(robot, "[robot].units", "units", ("deg", "rad"))
    elif angular:
        raise f.error("[robot].units", f"missing; expected 'deg' or 'rad', the units of {' and '.join(angular)}")
    else:
        units = "rad"
    scale = np.pi / 180.0 if units == "deg" else 1.0

    limits = _limits(f, limits_section, kind, joints, units, scale)
    home = f.vector(robot, "[robot].home", "home", joints, units) * scale if "home" in robot else None
    resolution = f.vector(robot, "[robot].resolution", "resolution", joints, "rad", scalar=True) if "resolution" in robot else None
    if resolution is not None and np.any(resolution < 0):
        j = int(np.argmax(resolution < 0))
        raise f.error("[robot].resolution", f"joint {j + 1} is {resolution[j]:g} rad, expected a resolution >= 0 (rad of one encoder count; 0: unknown)")

    kinematics, kinematics_key = _kinematics(f, kinematics_section, kind, joints, limits)
    port = f.integer(connection, "[connection].port", "port", minimum=0, maximum=65535) if "port" in connection else None
    host = f.string(connection, "[connection].host", "host") if "host" in connection else None
    sensor_type = f.string(connection, "[connection].sensor_type", "sensor_type") if "sensor_type" in connection else None
    keys = dict(FIELD_KEYS, kinematics=kinematics_key)
    try:
        return RobotDescription(
            name=name,
            joints=joints,
            dt=dt,
            limits=limits,
            kind=kind,
            kinematics=kinematics,
            port=port,
            host=host,
            sensor_type=sensor_type,
            home=home,
            resolution=resolution,
            source=source,
        )
    except _FieldError as exc:
        raise f.error(keys.get(exc.field, exc.field), exc.message) from None


def _limits(f: _File, section: dict | None, kind: str, joints: int, units: str, scale: float) -> JointLimits:
    """The file's limits in rad (for a sim, the r3's where the file gives none)."""
    if section is None and kind != "sim":
        raise FormatError(f"{f.path}: [limits]: missing; kind = {kind!r} needs position_min, position_max, speed and acceleration ({units})")
    section = section or {}
    values = {}
    r3 = ManutecR3Parameters()
    for key, field in _LIMIT_FIELDS.items():
        unit = units + _LIMIT_UNITS[key]
        if key in section:
            values[key] = f.vector(section, f"[limits].{key}", key, joints, unit) * scale
        elif kind == "sim" and joints == 6:
            values[key] = np.array(getattr(r3, field))
        elif kind == "sim":
            raise f.error("[robot].joints", f"kind = 'sim' simulates the six-axis Manutec r3, expected 6, got {joints}")
        else:
            raise f.error(f"[limits].{key}", f"missing; kind = {kind!r} needs all of position_min, position_max, speed and acceleration ({units})")
        if key in ("speed", "acceleration") and np.any(values[key] <= 0):
            j = int(np.argmax(values[key] <= 0))
            raise f.error(f"[limits].{key}", f"joint {j + 1} is {values[key][j] / scale:g} {unit}, expected a positive limit")
    lo, hi = values["position_min"], values["position_max"]
    if np.any(hi <= lo):
        j = int(np.argmax(hi <= lo))
        raise f.error("[limits].position_max", f"joint {j + 1} is {hi[j] / scale:g} {units}, expected above position_min ({lo[j] / scale:g} {units})")
    return JointLimits(lo, hi, values["speed"], values["acceleration"])


def _kinematics(f: _File, section: dict | None, kind: str, joints: int, limits: JointLimits) -> tuple[object | None, str]:
    """The kinematics of a ``[kinematics]`` section (None without), and the key it came from."""
    if section is None:
        return None, "[kinematics]"
    tool = f.vector(section, "[kinematics].tool_offset", "tool_offset", 3, "m", what="coordinate") if "tool_offset" in section else np.zeros(3)
    if "urdf" in section and "dh" in section:
        raise f.error("[kinematics]", "expected urdf or dh, got both")
    for key in ("base_link", "tip_link"):
        if key in section and "urdf" not in section:
            raise f.error(f"[kinematics].{key}", "only with urdf (the link names of a URDF file)")
    if "urdf" not in section and "dh" not in section:
        if kind == "sim":
            from ..kinematics import manutec_r3_kinematics

            return manutec_r3_kinematics(tool_offset=tool, position_min=limits.position_min, position_max=limits.position_max), "[kinematics].tool_offset"
        raise f.error(
            "[kinematics]", 'expected urdf = "file.urdf" or dh = [[a, alpha, d, theta_offset], ...] (leave the section out for joint-space work only)'
        )
    from .. import kinematics as kinematics_module

    if "dh" in section:
        key = "[kinematics].dh"
        rows = section["dh"]
        if not isinstance(rows, list) or len(rows) != joints:
            got = f"{len(rows)} rows" if isinstance(rows, list) else _shown(rows)
            raise f.error(key, f"expected {joints} rows [a, alpha, d, theta_offset] (m, rad, m, rad; classical DH), one per joint, got {got}")
        table = np.empty((joints, 4))
        for i, row in enumerate(rows):
            if not isinstance(row, list) or len(row) != 4 or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) for v in row):
                raise f.error(key, f"row {i + 1} (joint {i + 1}) is {_shown(row)}, expected [a, alpha, d, theta_offset]: four finite numbers (m, rad, m, rad)")
            table[i] = row
        build: Callable[..., Any] = kinematics_module.from_dh
        arguments: tuple = (table,)
        options: dict = {"tool_offset": tool, "position_min": limits.position_min, "position_max": limits.position_max}
    else:
        key = "[kinematics].urdf"
        urdf = Path(f.string(section, key, "urdf")).expanduser()
        if not urdf.is_absolute():
            urdf = f.path.parent / urdf
        if not urdf.is_file():
            raise f.error(key, f"no such file {str(urdf)!r} (a relative path is taken from the robot file's folder)")
        options = {"tool_offset": tool}
        for link in ("base_link", "tip_link"):
            options[link] = f.string(section, f"[kinematics].{link}", link) if link in section else None
        build = kinematics_module.from_urdf
        arguments = (urdf,)
    try:
        return build(*arguments, **options), key
    except ImportError as exc:  # yourdfpy missing: its message says what to install
        raise ImportError(f"{f.path}: {key}: {exc}") from exc
    except Exception as exc:  # noqa: BLE001  (a parser's or the builder's error: report it against the key)
        raise f.error(key, f"{type(exc).__name__}: {exc}") from None


def load_robot(path) -> PositionControlledRobot:
    """The robot a robot description file describes: ``read_robot(path).build()``.

    See :func:`read_robot` (what the file holds, what is refused) and
    :meth:`RobotDescription.build` (what is built: the simulated r3, KukaRsi or AbbEgm).
    """
    return read_robot(path).build()
