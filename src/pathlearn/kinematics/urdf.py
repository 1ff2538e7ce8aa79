"""Kinematics of a serial arm from its URDF file (:func:`from_urdf`), parsed with ``yourdfpy``
(the optional extra ``pip install pathlearn[urdf]``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import as_vector
from ..errors import FormatError
from .dh import dh_from_axes
from .serial import Kinematics

#: m and rad: largest difference between the DH kinematics and the URDF chain it was derived
#: from (checked at a few configurations) before the file is refused as not representable.
URDF_CHECK_TOLERANCE = 1e-9
#: The configurations (rad) at which that check is made, besides q = 0.
_CHECK_Q = np.array([[0.3, -0.7, 1.1, -1.9, 0.5, 2.3], [-2.5, 1.3, -0.4, 0.9, -2.2, -0.6]])


def _rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def _chain_tip(origins: list[np.ndarray], axes: list[np.ndarray | None], q: np.ndarray) -> np.ndarray:
    """Tip pose (4, 4) of the URDF chain at ``q``: each joint's origin, then its rotation."""
    T, j = np.eye(4), 0
    for origin, axis in zip(origins, axes):
        T = T @ origin
        if axis is not None:
            turn = np.eye(4)
            turn[:3, :3] = _rotation_about(axis, q[j])
            T, j = T @ turn, j + 1
    return T


def from_urdf(path, *, base_link: str | None = None, tip_link: str | None = None, tool_offset=(0.0, 0.0, 0.0)) -> Kinematics:
    """Kinematics of the serial arm of six revolute joints from ``base_link`` to ``tip_link``.

    Parameters
    ----------
    path : str or path-like
        A URDF file (only its links and joints are read; meshes are not loaded).
    base_link : str, optional
        Default: the root link (the one link that is no joint's child).
    tip_link : str, optional
        Default: the only leaf link below ``base_link`` that a movable joint carries (leaves
        fixed to the base itself, such as ROS-Industrial's ``base`` link, are passed over).
    tool_offset : (3,) m
        TCP position in the tip link's frame.

    Returns
    -------
    Kinematics
        Its frames:

        - world frame = ``base_link``'s frame. DH frame 0 is placed in it by ``base``, the
          identity when joint 1 turns about the base link's z axis (+z, through its origin).
        - TCP = the tip link's frame moved by ``tool_offset`` (along the tip link's axes): the
          pose :meth:`~pathlearn.kinematics.Kinematics.forward` reports is the tip link's
          (``tool_offset = 0``) or the tool's.
        - flange = DH frame 6: z along joint 6's axis, origin the point of that axis nearest
          the tip link's origin, x along DH x_5 (see :func:`~pathlearn.kinematics.dh.dh_from_axes`).
          It is the tip link's frame when that frame lies on joint 6's axis with z along it and
          x along x_5; otherwise the tip's pose in it becomes ``tool_rotation`` and part of the
          returned ``tool_offset`` (= tip origin in the flange + ``tool_rotation @ tool_offset``).
        - ``q = 0`` is the URDF's zero configuration, each joint turning positively about its
          ``<axis>``; ``position_min``/``position_max`` are the ``<limit lower upper>`` of the
          joints (rad).

    The DH table is checked against the file's chain (its tip pose at q = 0 and two other
    configurations, to :data:`URDF_CHECK_TOLERANCE`): joint axes nearly but not quite parallel
    (between about 1e-12 and 1e-8 rad apart) put their common normal so far away that classical
    DH cannot hold the geometry in double precision, and such a file is refused.

    Fixed joints anywhere in the chain are folded into it. Continuous, prismatic, planar and
    floating joints and mimic joints in the chain are refused, as are chains of other than six
    revolute joints (pathlearn's :class:`~pathlearn.kinematics.Kinematics` has six). Velocity,
    effort, calibration and safety-controller values are not read.

    Raises
    ------
    ImportError
        ``yourdfpy`` is not installed (``pip install pathlearn[urdf]``).
    FileNotFoundError
        No file at ``path``.
    FormatError
        The file is not a readable URDF, or its chain cannot be represented, naming the file
        and the joint or link.
    """
    try:
        import yourdfpy
    except ImportError as exc:
        raise ImportError('reading a URDF needs the parser yourdfpy: pip install "pathlearn[urdf]" (or pip install yourdfpy)') from exc
    where = str(path) if isinstance(path, (str, os.PathLike)) else repr(path)
    if not isinstance(path, (str, os.PathLike)) or not Path(path).is_file():
        raise FileNotFoundError(f"path: no such file {where!r}")
    tool = as_vector("tool_offset", tool_offset, size=3)
    try:
        robot = yourdfpy.URDF.load(
            os.fspath(path), build_scene_graph=False, build_collision_scene_graph=False, load_meshes=False, load_collision_meshes=False
        ).robot
        links = [link.name for link in robot.links]
        joints = list(robot.joints)
    except Exception as exc:  # yourdfpy and lxml raise many kinds for a malformed file
        raise FormatError(f"{where}: not a readable URDF file ({type(exc).__name__}: {exc})") from None
    if not links:
        raise FormatError(f"{where}: no <link> in the file (not a URDF robot description?)")

    parent_joint: dict[str, Any] = {}
    children: dict[str, list] = {name: [] for name in links}
    for joint in joints:
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in children:
                raise FormatError(f"{where}: joint {joint.name!r}: its {role} link {link!r} is not in the file")
        if joint.child in parent_joint:
            raise FormatError(
                f"{where}: link {joint.child!r} is the child of two joints, {parent_joint[joint.child].name!r} and {joint.name!r} (a URDF is a tree)"
            )
        parent_joint[joint.child] = joint
        children[joint.parent].append(joint)

    def chain_to(link: str, top: str) -> list | None:
        """Joints from ``top`` down to ``link``, or None if ``link`` is not below ``top``."""
        out, seen = [], set()
        while link != top:
            if link not in parent_joint or link in seen:
                return None
            seen.add(link)
            out.append(parent_joint[link])
            link = parent_joint[link].parent
        return out[::-1]

    if base_link is None:
        roots = [name for name in links if name not in parent_joint]
        if len(roots) != 1:
            raise FormatError(f"{where}: expected one root link, got {len(roots)}: {roots} (pass base_link)")
        base_link = roots[0]
    elif base_link not in children:
        raise FormatError(f"{where}: base_link {base_link!r} is not a link of the file (links: {links})")
    if tip_link is None:
        leaves = [name for name in links if not children[name] and name != base_link]
        below = {name: chain_to(name, base_link) for name in leaves}
        tips = [name for name, chain in below.items() if chain is not None and any(j.type != "fixed" for j in chain)]
        if len(tips) != 1:
            got = f"several: {tips}" if tips else "none"
            raise FormatError(f"{where}: expected one leaf link moved by the joints below base_link {base_link!r} (the arm's tip), got {got} (pass tip_link)")
        tip_link = tips[0]
    elif tip_link not in children:
        raise FormatError(f"{where}: tip_link {tip_link!r} is not a link of the file (links: {links})")
    chain = chain_to(tip_link, base_link)
    if chain is None:
        raise FormatError(f"{where}: tip_link {tip_link!r} is not below base_link {base_link!r}")

    origins: list[np.ndarray] = []
    axes: list[np.ndarray | None] = []
    names, lower, upper = [], [], []
    for joint in chain:
        label = f"{where}: joint {joint.name!r} ({joint.parent!r} to {joint.child!r})"
        if joint.type not in ("revolute", "fixed"):
            why = {
                "continuous": "it has no range; give it type 'revolute' with <limit lower upper>",
                "prismatic": "pathlearn's kinematics has revolute joints only",
            }.get(joint.type, "pathlearn's kinematics has revolute joints only")
            raise FormatError(f"{label} is {joint.type!r}: only 'revolute' and 'fixed' joints can be in the arm's chain ({why})")
        if joint.mimic is not None:
            raise FormatError(f"{label} mimics joint {joint.mimic.joint!r}: mimic joints cannot be in the arm's chain")
        origin = np.eye(4) if joint.origin is None else np.array(joint.origin, dtype=np.float64)
        if not np.isfinite(origin).all():
            raise FormatError(f"{label}: its <origin> is not finite (xyz and rpy must be numbers)")
        origins.append(origin)
        if joint.type == "fixed":
            axes.append(None)
            continue
        axis = np.array(joint.axis, dtype=np.float64)
        if axis.shape != (3,) or not np.isfinite(axis).all() or np.linalg.norm(axis) == 0:
            raise FormatError(f"{label}: its <axis xyz> must be three finite numbers, not all zero, got {axis.tolist()}")
        axes.append(axis / np.linalg.norm(axis))
        limit = joint.limit
        if limit is None or limit.lower is None or limit.upper is None:
            raise FormatError(f"{label}: a revolute joint needs <limit lower=... upper=...> (rad)")
        if not (np.isfinite(limit.lower) and np.isfinite(limit.upper)) or limit.lower > limit.upper:
            raise FormatError(f"{label}: its <limit> must have finite lower <= upper, got lower={limit.lower}, upper={limit.upper}")
        names.append(joint.name)
        lower.append(limit.lower)
        upper.append(limit.upper)
    if len(names) != 6:
        raise FormatError(f"{where}: expected 6 revolute joints from {base_link!r} to {tip_link!r} (pathlearn's Kinematics has six), got {len(names)}: {names}")

    points, directions, T = [], [], np.eye(4)
    for origin, turning in zip(origins, axes):
        T = T @ origin  # at q = 0 every joint frame is its parent's frame moved by the origin
        if turning is not None:
            points.append(T[:3, 3])
            directions.append(T[:3, :3] @ turning)
    table, base, tip_in_flange = dh_from_axes(points, directions, T)
    tool_rotation = tip_in_flange[:3, :3]
    kinematics = Kinematics(
        **table,
        tool_offset=tip_in_flange[:3, 3] + tool_rotation @ tool,
        position_min=np.array(lower),
        position_max=np.array(upper),
        base=base,
        tool_rotation=tool_rotation,
    )
    offset = np.eye(4)
    offset[:3, 3] = tool
    for q in np.vstack([np.zeros(6), _CHECK_Q]):
        expected = _chain_tip(origins, axes, q) @ offset
        p, R = kinematics.forward(q)
        gap = max(np.abs(p - expected[:3, 3]).max(), np.abs(R - expected[:3, :3]).max())
        if gap > URDF_CHECK_TOLERANCE:
            raise FormatError(
                f"{where}: the DH table derived for joints {names} differs from the file's chain by {gap:.3g} (m or rad) at q = {q.tolist()}: "
                "nearly parallel joint axes make classical DH ill-conditioned"
            )
    return kinematics
