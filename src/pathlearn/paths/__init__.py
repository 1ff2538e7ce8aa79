"""Off-line programmed TCP paths and their joint-space form.

>>> import pathlearn as pl
>>> path = pl.paths.circle(center=(1.1, 0.0, 1.0), radius=0.1, speed=0.375)
>>> q_des = pl.paths.to_joints(path, robot.kinematics, q0=robot.home)  # doctest: +SKIP

Paths are sampled at their own ``dt`` (the shape functions' default 0.008 s; pass the robot's
``dt``); ``to_joints`` returns a :class:`~pathlearn.TimeSeries` carrying it, and
:func:`resample` changes it explicitly; :func:`retime` runs a path slower or faster at its period.
"""

from .joints import to_joints
from .path import ORIENTATIONS, Path, concatenate, orientation_matrix, sampled
from .profile import cycloidal_profile
from .resample import resample, retime
from .shapes import PLANES, circle, corner_reach, line, rectangle

__all__ = [
    "ORIENTATIONS",
    "PLANES",
    "Path",
    "circle",
    "concatenate",
    "corner_reach",
    "cycloidal_profile",
    "line",
    "orientation_matrix",
    "rectangle",
    "resample",
    "retime",
    "sampled",
    "to_joints",
]
