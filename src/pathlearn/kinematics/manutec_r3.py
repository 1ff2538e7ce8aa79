"""The Manutec r3's kinematics (DH table of ../shared/reference/manutec-r3.md), and the DH table
of any chain of its layout (:func:`dh_from_chain`), from which the simulated robot reports its
kinematics."""

from __future__ import annotations

import numpy as np

from ..errors import ShapeError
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

_ALPHA = MANUTEC_R3_DH["alpha"]
_TOL = 1e-12  #: m and rad: what counts as zero, parallel or intersecting


def manutec_r3_kinematics(tool_offset=DEFAULT_TOOL_OFFSET, position_min=None, position_max=None) -> Kinematics:
    """Kinematics of the Manutec r3 with a tool ``tool_offset`` (3,) m in the flange frame."""
    return Kinematics(**{k: np.asarray(v) for k, v in MANUTEC_R3_DH.items()}, tool_offset=tool_offset, position_min=position_min, position_max=position_max)


def dh_from_chain(joint_offsets, joint_axes) -> tuple[dict, np.ndarray]:
    """Classical DH table of a six-joint chain of the r3's spherical-wrist layout, and its flange.

    The chain is the simulator's description (:class:`pathlearn.sim.ManutecR3Parameters`): joint
    ``i`` sits at ``joint_offsets[i]`` in the frame of joint ``i - 1`` (the world for joint 1) and
    turns about ``joint_axes[i]``; at ``q = 0`` every joint frame is parallel to the world. The
    layout is that of :data:`MANUTEC_R3_DH`: joint 1 turns about the world z axis through the
    origin; alpha = -90, 0, -90, 90, -90, 0 deg (joints 2 and 3 parallel, the others
    perpendicular to their predecessor); d2 = d3 = d5 = 0 and a4 = a5 = a6 = 0 (joints 4-6
    intersect in the wrist centre); joints 4-6 have zero theta offsets; the flange (DH frame
    6) is at the origin of joint 6.

    Parameters
    ----------
    joint_offsets : (6, 3) m
    joint_axes : (6, 3), unit vectors

    Returns
    -------
    table : dict of (6,) tuples ``d`` m, ``a`` m, ``alpha`` rad, ``theta_offset`` rad, like
        :data:`MANUTEC_R3_DH` (``Kinematics(**table)``)
    flange_rotation : (3, 3), the DH flange frame's axes (columns) in the chain's frame of joint 6:
        a point ``c`` in the flange frame is ``flange_rotation @ c`` in the chain's frame

    Raises
    ------
    ValueError
        A chain this layout cannot express, naming the joint and what differs.
    """
    offsets, axes = np.array(joint_offsets, dtype=np.float64), np.array(joint_axes, dtype=np.float64)
    if offsets.shape != (6, 3) or axes.shape != (6, 3):
        raise ShapeError(f"joint_offsets, joint_axes: expected shape (6, 3), got {offsets.shape} and {axes.shape}")
    up = np.array([0.0, 0.0, 1.0])
    if np.abs(axes[0] - up).max() > _TOL or np.abs(offsets[0, :2]).max() > _TOL:
        raise ValueError(
            "joint_axes, joint_offsets: joint 0 (the first) must turn about the world z axis through the origin "
            f"(the DH base frame), got axis {axes[0].tolist()} through {offsets[0].tolist()} m"
        )
    d, a, theta = np.zeros(6), np.zeros(6), np.zeros(6)
    x = np.array([1.0, 0.0, 0.0])  # DH x_{i-1}, world; DH frame 0 is the world
    rest = offsets[0].copy()  # origin of joint i + 1 from the DH origin o_{i-1}
    for i in range(6):
        z_prev = axes[i]  # DH z_{i-1}: the axis of joint i + 1
        z_next = axes[i + 1] if i < 5 else z_prev  # DH z_i (the flange's is joint 6's)
        r = rest + offsets[i + 1] if i < 5 else rest  # a point of the next axis (the flange for i = 5)
        if _ALPHA[i] == 0.0:
            if np.abs(z_next - z_prev).max() > _TOL:
                raise ValueError(f"joint_axes: joint {i + 1} must be parallel to joint {i}, got {z_next.tolist()} and {z_prev.tolist()}")
            along = np.dot(r, z_prev)
            normal = r - along * z_prev
            a[i] = np.linalg.norm(normal)
            d[i] = along if i == 5 else 0.0  # the flange is at joint 6's origin; a parallel normal runs through o_{i-1}
            x_next = normal / a[i] if a[i] > _TOL else x
        else:
            if abs(np.dot(z_prev, z_next)) > _TOL:
                raise ValueError(f"joint_axes: joint {i + 1} must be perpendicular to joint {i}, got {z_next.tolist()} and {z_prev.tolist()}")
            x_next = np.cross(z_prev, z_next) if _ALPHA[i] > 0 else np.cross(z_next, z_prev)  # x_i turns z_{i-1} into z_i by alpha_i
            d[i], a[i] = np.dot(r, z_prev), np.dot(r, x_next)
        theta[i] = np.arctan2(np.dot(np.cross(x, x_next), z_prev), np.dot(x, x_next))
        rest = r - d[i] * z_prev - a[i] * x_next
        x = x_next
    zeros = {
        "d2": d[1],
        "d3": d[2],
        "d5": d[4],
        "a4": a[3],
        "a5": a[4],
        "a6": a[5],
        "theta_offset4": theta[3],
        "theta_offset5": theta[4],
        "theta_offset6": theta[5],
    }
    wrong = {name: value for name, value in zeros.items() if abs(value) > _TOL}
    if wrong:
        got = ", ".join(f"{name} = {value:.6g}" for name, value in wrong.items())
        raise ValueError(
            f"joint_offsets, joint_axes: not the r3's spherical-wrist layout (expected d2 = d3 = d5 = a4 = a5 = a6 = 0 and zero theta offsets of joints 4-6), got {got}"
        )
    table = {"d": tuple(d), "a": tuple(a), "alpha": _ALPHA, "theta_offset": tuple(theta)}
    return table, np.column_stack([x, np.cross(axes[5], x), axes[5]])
