"""A user's robot and data in files: robot descriptions (TOML), logs, paths and commands (CSV or Parquet).

>>> robot = pl.load_robot("robot.toml")                        # doctest: +SKIP
>>> run = pl.io.read_log("log.csv", degrees=True, columns={"time": "t", "command": "cmd_{}", "measured": "act_{}"})  # doctest: +SKIP
>>> path = pl.io.read_path("joints.csv", dt=robot.dt)         # doctest: +SKIP
>>> tcp = pl.io.read_path("path.csv", dt=robot.dt, kinematics=robot.kinematics, q0=robot.home)  # doctest: +SKIP
>>> print(tcp.note)                                           # doctest: +SKIP
>>> pl.io.write_commands("commands.csv", u, robot.dt, limits=robot.limits)  # doctest: +SKIP

- :func:`read_robot` / :func:`load_robot` (``pl.load_robot``): :mod:`.robot_file`.
- :func:`read_log`, :func:`write_log`: a :class:`pathlearn.Run` as ``time, command_i, measured_i``
  (:mod:`.logs`).
- :func:`read_path`: joint (``time, q_i``) or Cartesian (``time, x, y, z[, qw, qx, qy, qz]``)
  paths, resampled to the robot's period in a reported step (:class:`PathFile`); a Cartesian
  path needs ``kinematics=`` (and ``q0=``, the branch of its inverse, only with it);
  :func:`write_commands`: ``time, command_i`` for a controller that replays files;
  :func:`write_path`: a :class:`pathlearn.paths.Path` as ``time, x, y, z, qw, qx, qy, qz``
  (:mod:`.path_files`).
- :func:`read_poses`: joint poses to visit, one per row (``q_1 .. q_n``, no time column), e.g. a
  static calibration's (:mod:`.poses`).
- :func:`read_tcp_log`, :func:`write_tcp_log`: an external sensor's log (``time, x, y, z[, qw,
  qx, qy, qz]``, its own clock, gaps allowed) as a :class:`pathlearn.TcpMeasurement`;
  :class:`TcpLog`: a sensor reading one such file per run, for ``learn_path(..., sensor=)``
  (:mod:`.tcp_logs`).
- Tables are CSV or Parquet by the file's suffix (``.csv``, ``.parquet``, ``.pq``; Parquet needs
  ``pyarrow``, the extra ``pathlearn[parquet]``). ``columns=`` maps our column names to a file's
  (:func:`parse_columns` reads the command line's ``time=t,command=cmd_{}``);
  :func:`check_output` checks an output file name before any work. Errors in a file
  are :class:`pathlearn.FormatError` naming the file, the row (CSV: its line number) and the
  column, or the key of a robot file.
"""

from ._columns import parse_columns
from ._tables import FORMATS, check_output
from .logs import read_log, write_log
from .path_files import PathFile, read_path, write_commands, write_path
from .poses import read_poses
from .robot_file import ManutecR3WithHome, RobotDescription, load_robot, read_robot
from .tcp_logs import TcpLog, read_tcp_log, write_tcp_log

__all__ = [
    "FORMATS",
    "ManutecR3WithHome",
    "check_output",
    "PathFile",
    "RobotDescription",
    "TcpLog",
    "load_robot",
    "parse_columns",
    "read_log",
    "read_path",
    "read_poses",
    "read_robot",
    "read_tcp_log",
    "write_commands",
    "write_log",
    "write_path",
    "write_tcp_log",
]
