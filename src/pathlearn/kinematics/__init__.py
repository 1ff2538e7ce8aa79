"""Forward, differential and inverse kinematics (world frame: base, z up, x forward; metres)."""

from .manutec_r3 import DEFAULT_TOOL_OFFSET, MANUTEC_R3_DH, MANUTEC_R3_HOME, dh_from_chain, manutec_r3_kinematics
from .serial import Kinematics

__all__ = ["DEFAULT_TOOL_OFFSET", "Kinematics", "MANUTEC_R3_DH", "MANUTEC_R3_HOME", "dh_from_chain", "manutec_r3_kinematics"]
