"""Forward, differential and inverse kinematics (world frame: base, z up, x forward; metres).

:func:`from_dh` builds the kinematics of any six-axis arm of revolute joints from its classical
DH table, :func:`from_urdf` from its URDF file; :func:`manutec_r3_kinematics` is the simulated
robot's. The inverse is analytic for the r3's spherical-wrist layout and numerical otherwise
(:attr:`Kinematics.inverse_method`). :func:`gravity_regressor` gives the torques gravity exerts on
the joints, linear in the links' masses and first moments.
"""

from .dh import from_dh
from .gravity import GRAVITY, gravity_parameters, gravity_regressor
from .manutec_r3 import DEFAULT_TOOL_OFFSET, MANUTEC_R3_DH, MANUTEC_R3_HOME, dh_from_chain, manutec_r3_kinematics
from .serial import Kinematics
from .urdf import from_urdf

__all__ = [
    "DEFAULT_TOOL_OFFSET",
    "GRAVITY",
    "Kinematics",
    "MANUTEC_R3_DH",
    "MANUTEC_R3_HOME",
    "dh_from_chain",
    "from_dh",
    "from_urdf",
    "gravity_parameters",
    "gravity_regressor",
    "manutec_r3_kinematics",
]
