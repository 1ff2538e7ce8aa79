"""The Manutec r3's kinematics (DH table of ../shared/reference/manutec-r3.md)."""

from __future__ import annotations

import numpy as np

from .serial import Kinematics

#: Classical DH table: d [m], a [m], alpha [rad], theta offset [rad] (joint i's angle is q_i + offset).
MANUTEC_R3_DH = {
    "d": (0.675, 0.0, 0.0, 0.600, 0.0, 0.125),
    "a": (0.300, 0.650, 0.155, 0.0, 0.0, 0.0),
    "alpha": tuple(np.radians([-90.0, 0.0, -90.0, 90.0, -90.0, 0.0])),
    "theta_offset": tuple(np.radians([0.0, -90.0, -90.0, 0.0, 0.0, 0.0])),
}

#: Default tool: a wrist force sensor and gripper, TCP 0.25 m out along the flange axis, where
#: the Modelica model puts the load's centre of mass along that axis.
DEFAULT_TOOL_OFFSET = (0.0, 0.0, 0.25)

#: Mid-workspace configuration, gripper downside: upper arm 20 deg forward, forearm horizontal,
#: tool z pointing straight down, tool x forward, joint 4 at zero. With the default tool the TCP
#: is at (1.122, 0, 1.066) m.
MANUTEC_R3_HOME = np.radians([0.0, 20.0, 70.0, 0.0, 90.0, 0.0])


def manutec_r3_kinematics(tool_offset=DEFAULT_TOOL_OFFSET, position_min=None, position_max=None) -> Kinematics:
    """Kinematics of the Manutec r3 with a tool ``tool_offset`` (3,) m in the flange frame."""
    return Kinematics(**MANUTEC_R3_DH, tool_offset=tool_offset, position_min=position_min, position_max=position_max)
