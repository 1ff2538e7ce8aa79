"""Paths from files, and commands to files for a controller that replays them.

A path file (CSV or Parquet, by the suffix) is either

- a **joint path**: ``time`` (s) and ``q_1 .. q_n`` (rad, or degrees with ``degrees=True``), or
- a **Cartesian path**: ``time`` (s) and the TCP position ``x, y, z`` (m, world frame), with the
  tool orientation as a unit quaternion ``qw, qx, qy, qz`` (scalar first; all four or none;
  norms within :data:`QUATERNION_TOLERANCE` of 1 are normalised). Without a quaternion the
  orientation is ``orientation=`` (default ``"downside"``).

:func:`read_path` takes the file's period from its time column (as :func:`~pathlearn.io.read_log`
does) and resamples the path to the robot's period in one explicit step that it reports
(:class:`PathFile`). A command file (:func:`write_commands`) is ``time, command_1 ..
command_n``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path as FilePath

import numpy as np

from .._validation import as_count, as_signal, check_dt, check_period
from ..errors import FormatError, LimitError, ShapeError
from ..interfaces import JointLimits, TimeSeries
from ..paths import Path, orientation_matrix, resample, to_joints
from ._columns import resolve_mapping
from ._tables import Column, Table, check_jitter, distinct, flag, has_column_group, joint_columns, output_path, read_timed_columns, write_table

__all__ = ["PathFile", "QUATERNION_TOLERANCE", "read_path", "write_commands", "write_path"]

#: A quaternion whose norm differs from 1 by more than this is refused (not an orientation).
QUATERNION_TOLERANCE = 1e-3
_POSITION = ("x", "y", "z")
_QUATERNION = ("qw", "qx", "qy", "qz")
_KINDS = ("joint", "cartesian")
#: What to say when a column is missing.
HINT = "; name the file's columns with columns=, e.g. {'time': 't', 'q': 'joint_{}'} or {'time': 't', 'x': 'X', 'y': 'Y', 'z': 'Z'}"


@dataclass(frozen=True, eq=False)
class PathFile:
    """A path read by :func:`read_path`, with what was done to it.

    Attributes
    ----------
    kind : "joint" or "cartesian", what the file holds
    joints : TimeSeries (n_samples, n_joints) rad at ``dt``, or None: the file's joint path, or
        the Cartesian path turned into joints by the ``kinematics`` given to :func:`read_path`
        (None for a Cartesian file read without kinematics)
    cartesian : pathlearn.paths.Path at ``dt``, or None: the file's Cartesian path, or the joint
        path's TCP by the ``kinematics`` given (None for a joint file read without kinematics)
    dt : float s, the period of ``joints`` and ``cartesian`` (the one asked for)
    source : pathlib.Path, the file
    source_dt : float s, the period of the file's time column
    source_rows : int, the file's data rows
    start_time : float s, the file's first time stamp (the path starts there: its sample 0)
    resampled_from : float s or None, ``source_dt`` when the path was resampled to ``dt``,
        None when the file was already at ``dt`` (to 1e-9) and its rows are the samples
    """

    kind: str
    joints: TimeSeries | None
    cartesian: Path | None
    dt: float
    source: FilePath
    source_dt: float
    source_rows: int
    start_time: float
    resampled_from: float | None

    @property
    def n_samples(self) -> int:
        """Samples at ``dt``."""
        if self.joints is not None:
            return self.joints.shape[0]
        return 0 if self.cartesian is None else self.cartesian.n_samples

    @property
    def note(self) -> str:
        """One line saying what was read and how it was resampled (for the command line)."""
        what = "joint path" if self.kind == "joint" else "Cartesian path"
        rows = f"{self.source}: {what}, {self.source_rows} rows every {_ms(self.source_dt)}"
        if self.resampled_from is None:
            return f"{rows}, already at the robot's period: not resampled"
        how = "cubic spline" if self.kind == "joint" else "cubic spline for the positions, slerp for the orientations"
        return f"{rows}, resampled to {self.n_samples} samples every {_ms(self.dt)} ({how}; the last sample holds the end)"

    def __str__(self) -> str:
        return self.note


def _ms(seconds: float) -> str:
    return f"{seconds * 1e3:.6g} ms"


def read_path(
    path,
    *,
    dt,
    kinematics=None,
    q0=None,
    kind=None,
    n_joints=None,
    degrees=False,
    columns=None,
    jitter=0.01,
    orientation=None,
    name=None,
) -> PathFile:
    """A joint or Cartesian path from a file, resampled to the period ``dt``.

    The file's period comes from its time column, checked as :func:`~pathlearn.io.read_log`
    checks it (increasing, no gaps, within ``jitter`` of a uniform grid); its rows are taken on
    that grid. A file at another period than ``dt`` is resampled by
    :func:`pathlearn.paths.resample` (cubic splines for positions and joint angles, slerp for
    orientations, samples ``0, dt, 2 dt, ...`` over the file's span, the last one holding the
    end); the result says so (:attr:`PathFile.resampled_from`, :attr:`PathFile.note`).

    Parameters
    ----------
    path : str or path, ``.csv``, ``.parquet`` or ``.pq``; layout in the module's docstring
    dt : float s, the period wanted (the robot's ``dt``)
    kinematics : pathlearn.kinematics.Kinematics, optional
        With it the result has both forms: a Cartesian path is turned into joints
        (:func:`pathlearn.paths.to_joints` after resampling), a joint path gets its TCP path.
    q0 : (6,) rad, optional, a configuration on the wanted branch for that inverse (``to_joints``'s)
    kind : "joint", "cartesian" or None
        What the file holds; default: found from its columns (a file with both is refused).
    n_joints : int, optional, joints of a joint path (default: as many ``q_i`` as there are)
    degrees : bool, the joint angles are in degrees (joint paths only)
    columns : dict, optional
        Our column names (``time``, ``q`` or ``q_i``, ``x, y, z, qw, qx, qy, qz``) to the file's;
        forms as in :func:`~pathlearn.io.read_log`.
    jitter : float, share of the period in [0, 0.5), default 0.01
    orientation : "downside", "upside" or a (3, 3) rotation, optional
        The tool orientation of a Cartesian file without quaternion columns (default "downside").
    name : str, optional, the Cartesian path's name (default the file's stem)

    Returns
    -------
    PathFile

    Raises
    ------
    FileNotFoundError, FormatError
        As :func:`~pathlearn.io.read_log`; also a Cartesian file with some but not all of the
        quaternion columns or a quaternion that is not a unit one (naming row and column).
    LimitError
        With ``kinematics``: a Cartesian path out of reach or through a singularity (samples
        counted at ``dt``).
    """
    dt = check_dt("dt", dt)
    jitter = check_jitter(jitter)
    degrees = flag("degrees", degrees)
    if kind not in (None, *_KINDS):
        raise ValueError(f"kind: expected 'joint', 'cartesian' or None (from the file's columns), got {kind!r}")
    if n_joints is not None:
        n_joints = as_count("n_joints", n_joints, minimum=1)
    if name is not None and not isinstance(name, str):
        raise TypeError(f"name: expected a str, got {type(name).__name__}")
    if q0 is not None and kinematics is None:
        raise ValueError("q0: chooses the branch of the inverse kinematics; pass kinematics= too (or leave q0 out)")
    mapping = resolve_mapping(columns, singles=("time", *_POSITION, *_QUATERNION), groups=("q",))
    table = Table(path)
    time = Column("time", mapping.single("time"), "time")
    if time.name not in table.header:
        raise table.missing(time, HINT)
    position = [Column(key, mapping.single(key), "real") for key in _POSITION]
    group = mapping.groups["q"]
    if kind is None:
        joint_file = group.names is not None or group.name(1) in table.header
        cartesian_file = all(c.name in table.header for c in position)
        if joint_file and cartesian_file:
            raise FormatError(
                f"{table.path}: has joint ({group.name(1)!r} ..) and Cartesian ({', '.join(repr(c.name) for c in position)}) columns; pass kind='joint' or kind='cartesian'"
            )
        if not (joint_file or cartesian_file):
            raise FormatError(
                f"{table.path}: expected a joint path ({time.name!r}, {group.name(1)!r} ..) or a Cartesian path ({time.name!r}, "
                f"{', '.join(repr(c.name) for c in position)}); the file's columns are {', '.join(map(repr, table.header[:20]))}{HINT}"
            )
        kind = "joint" if joint_file else "cartesian"
    if kind == "joint":
        wanted = [time, *joint_columns(table, group, n_joints, "deg" if degrees else "rad", HINT)]
    else:
        if degrees:
            raise ValueError(f"degrees: applies to joint paths (q_1 .. q_n); {table.path} is read as a Cartesian path (x, y, z in m)")
        if n_joints is not None:
            raise ValueError(f"n_joints: applies to joint paths; {table.path} is read as a Cartesian path")
        for column in position:
            if column.name not in table.header:
                raise table.missing(column, HINT)
        quaternion = [Column(key, mapping.single(key), "real") for key in _QUATERNION]
        has_quaternion = has_column_group(table, quaternion, f"; a Cartesian path has all four of {', '.join(_QUATERNION)} or none")
        if has_quaternion and orientation is not None:
            raise ValueError(f"orientation: {table.path} has its own orientations (quaternion columns); leave orientation out")
        wanted = [time, *position, *(quaternion if has_quaternion else [])]
    values, source_dt = read_timed_columns(table, wanted, time, jitter)
    same = abs(source_dt - dt) <= 1e-9 * dt
    source_dt_used = dt if same else source_dt
    joints: TimeSeries | None = None
    cartesian: Path | None = None
    label = name if name is not None else table.path.stem
    if kind == "joint":
        q = np.column_stack([values[c.ours] for c in wanted[1:]])
        if degrees:
            q = np.radians(q)
        series = TimeSeries(q, source_dt_used)
        joints = series if same else resample(series, dt)
        if kinematics is not None:
            try:
                p, R = kinematics.forward(joints)
            except ShapeError as exc:
                raise ShapeError(f"{table.path}: {q.shape[1]} joint columns, but kinematics does not take them ({exc})") from None
            cartesian = Path(dt=dt, position=p, rotation=R, name=label)
    else:
        p = np.column_stack([values[key] for key in _POSITION])
        if "qw" in values:
            rotation = _rotations(table, values, wanted[4:])
        else:
            rotation = orientation_matrix("downside" if orientation is None else orientation)
        source = Path(dt=source_dt_used, position=p, rotation=rotation, name=label)
        cartesian = source if same else resample(source, dt)
        if kinematics is not None:
            try:
                joints = to_joints(cartesian, kinematics, q0=q0)
            except LimitError as exc:
                raise LimitError(f"{table.path}: {exc} (samples counted at dt = {dt:g} s)") from None
    return PathFile(
        kind=kind,
        joints=joints,
        cartesian=cartesian,
        dt=dt,
        source=table.path,
        source_dt=source_dt,
        source_rows=table.n_rows,
        start_time=float(values["time"][0]),
        resampled_from=None if same else source_dt,
    )


def _rotations(table: Table, values: dict, columns: list[Column]) -> np.ndarray:
    """Rotation matrices (n, 3, 3) from the unit quaternions (w, x, y, z) of the file."""
    from scipy.spatial.transform import Rotation

    quat = np.column_stack([values[key] for key in _QUATERNION])
    norm = np.linalg.norm(quat, axis=1)
    bad = np.abs(norm - 1.0) > QUATERNION_TOLERANCE
    if bad.any():
        k = int(np.argmax(bad))
        raise FormatError(
            f"{table.cell(k, columns[0])}: the quaternion ({', '.join(f'{v:.6g}' for v in quat[k])}) has norm {norm[k]:.6g}, "
            f"expected a unit quaternion (qw, qx, qy, qz; norm within {QUATERNION_TOLERANCE:g} of 1)"
        )
    quat = quat / norm[:, None]
    return Rotation.from_quat(quat[:, [1, 2, 3, 0]]).as_matrix()


def write_commands(path, commands, dt, *, degrees=False, columns=None, limits=None, overwrite=False):
    """Write joint commands as ``time, command_1 .. command_n`` for a controller that replays files.

    ``time`` is ``k * dt`` (s). CSV floats are written in Python's shortest round-trip form (they
    read back bit for bit); Parquet stores float64.

    Parameters
    ----------
    path : str or path, ending in ``.csv``, ``.parquet`` or ``.pq``
    commands : (n_samples, n_joints) rad, n_samples >= 2; a :class:`~pathlearn.TimeSeries` must
        carry ``dt``
    dt : float s, the command period
    degrees : bool, write the commands in degrees
    columns : dict, optional, our names (``time``, ``command`` or ``command_i``) to the file's,
        as :func:`~pathlearn.io.read_log` takes them
    limits : JointLimits, optional, refuse commands outside them (``limits.check``) before writing
    overwrite : bool, replace an existing file (default: refuse with ``FileExistsError``)

    Returns
    -------
    pathlib.Path, the file written
    """
    dt = check_dt("dt", dt)
    check_period("commands", commands, dt, owner="dt")
    u = as_signal("commands", commands, min_samples=2)
    degrees = flag("degrees", degrees)
    if limits is not None:
        if not isinstance(limits, JointLimits):
            raise TypeError(f"limits: expected a pathlearn.JointLimits, got {type(limits).__name__}")
        limits.check(u, dt, name="commands", owner="dt")
    out = output_path(path, overwrite=overwrite)
    mapping = resolve_mapping(columns, singles=("time",), groups=("command",))
    group = mapping.groups["command"]
    group.check_count(u.shape[1])
    names = [Column("time", mapping.single("time"), "time"), *(Column(group.ours(i), group.name(i), "rad") for i in range(1, u.shape[1] + 1))]
    distinct(out, names)
    values = np.degrees(u) if degrees else u
    data = {names[0].name: np.arange(u.shape[0]) * dt}
    data.update({c.name: np.ascontiguousarray(values[:, i]) for i, c in enumerate(names[1:])})
    return write_table(out, data, overwrite=overwrite)


def write_path(path, tcp_path: Path, *, overwrite=False):
    """Write a Cartesian path as ``time, x, y, z, qw, qx, qy, qz`` (s, m, unit quaternion scalar
    first), the layout :func:`read_path` reads back (positions bit for bit in CSV, rotations to
    1e-15).

    Parameters
    ----------
    path : str or path, ending in ``.csv``, ``.parquet`` or ``.pq``
    tcp_path : pathlearn.paths.Path, e.g. from :func:`pathlearn.paths.circle`
    overwrite : bool, replace an existing file (default: refuse with ``FileExistsError``)

    Returns
    -------
    pathlib.Path, the file written
    """
    from scipy.spatial.transform import Rotation

    if not isinstance(tcp_path, Path):
        raise TypeError(f"tcp_path: expected a pathlearn.paths.Path, got {type(tcp_path).__name__}")
    out = output_path(path, overwrite=overwrite)
    n = tcp_path.n_samples
    xyzw = Rotation.from_matrix(np.broadcast_to(tcp_path.rotation, (n, 3, 3))).as_quat()
    quat = np.where(xyzw[:, 3:] < 0, -xyzw, xyzw)  # one sign, scalar >= 0
    data = {"time": np.arange(n) * tcp_path.dt}
    data.update({name: np.ascontiguousarray(tcp_path.position[:, i]) for i, name in enumerate(_POSITION)})
    data.update({name: np.ascontiguousarray(quat[:, i]) for name, i in zip(_QUATERNION, (3, 0, 1, 2))})
    return write_table(out, data, overwrite=overwrite)
