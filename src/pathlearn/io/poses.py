"""Poses from a file: joint configurations to visit, one per row, e.g. the rests of a static calibration.

Layout (our column names; ``columns=`` maps them to a file's own, as :func:`~pathlearn.io.read_log`):

==================  ===============  ==================================================
column              unit             holds
==================  ===============  ==================================================
``q_1 .. q_n``      rad (or deg)     one pose per row, in the order the robot visits them
==================  ===============  ==================================================

Other columns (a ``name``, a ``time``) are ignored. Poses have no period: unlike a joint path
(:func:`~pathlearn.io.read_path`) the file needs no time column, and the robot moves between
its rows as the caller plans (:func:`pathlearn.sensing.calibration_motion`).
"""

from __future__ import annotations

import numpy as np

from .._validation import as_count
from ..errors import FormatError, LimitError, ShapeError
from ..interfaces import JointLimits
from ._columns import resolve_mapping
from ._tables import Table, distinct, flag, joint_columns

__all__ = ["read_poses"]

#: What to say when a column is missing.
HINT = "; a pose file has one pose per row in columns q_1 .. q_n; name the file's columns with columns=, e.g. {'q': 'joint_{}'}"


def read_poses(path, *, n_joints=None, degrees=False, columns=None, limits=None) -> np.ndarray:
    """The poses (M, n_joints) rad of a file (CSV or Parquet, by the suffix), one per row.

    Parameters
    ----------
    path : str or path, ``.csv``, ``.parquet`` or ``.pq``; layout in the module's docstring
    n_joints : int, optional, joints to read (``q_1 .. q_n``); default: as many ``q_i`` as the
        file has, from 1 on
    degrees : bool, the file's angles are in degrees (the result is in rad)
    columns : dict, optional, our names (``q`` or ``q_i``) to the file's, e.g. ``{"q": "joint_{}"}``
    limits : JointLimits, optional, refuse a pose outside its position limits (naming the cell)

    Returns
    -------
    (M, n_joints) float64 rad, M >= 1, a new array

    Raises
    ------
    FileNotFoundError
        No such file.
    FormatError
        A file that is no table, no ``q_1`` column, no data row, an empty, non-numeric or NaN
        cell; naming the file, the row (CSV: the line number; Parquet: the data row from 1) and
        the column.
    LimitError
        With ``limits``: a pose outside the position limits, naming the file, row and column
        (``sample`` the pose, ``joint`` from 0).
    ShapeError
        With ``limits``: another number of joint columns than the limits have joints.
    """
    degrees = flag("degrees", degrees)
    if n_joints is not None:
        n_joints = as_count("n_joints", n_joints, minimum=1)
    if limits is not None and not isinstance(limits, JointLimits):
        raise TypeError(f"limits: expected a pathlearn.JointLimits, got {type(limits).__name__}")
    mapping = resolve_mapping(columns, singles=(), groups=("q",))
    table = Table(path)
    wanted = joint_columns(table, mapping.groups["q"], n_joints, "deg" if degrees else "rad", HINT)
    distinct(table.path, wanted)
    values = table.read(wanted)
    if table.n_rows == 0:
        raise FormatError(f"{table.path}: no data row, expected at least one pose (a row of {', '.join(c.name for c in wanted)})")
    raw = np.column_stack([values[c.ours] for c in wanted])
    poses = np.radians(raw) if degrees else raw
    if limits is None:
        return poses
    if poses.shape[1] != limits.n_joints:
        raise ShapeError(
            f"{table.path}: {poses.shape[1]} joint columns ({wanted[0].name} .. {wanted[-1].name}), expected {limits.n_joints}, one per joint of the limits"
        )
    unit = "deg" if degrees else "rad"
    for bound, sign, word in ((limits.position_min, -1.0, "below"), (limits.position_max, 1.0, "above")):
        bad = sign * (poses - bound) > 1e-9
        if bad.any():
            k, j = (int(i) for i in np.argwhere(bad)[0])
            shown = f"{raw[k, j]:.6g} deg ({poses[k, j]:.6g} rad)" if degrees else f"{poses[k, j]:.6g} rad"
            allowed = np.degrees([limits.position_min[j], limits.position_max[j]]) if degrees else [limits.position_min[j], limits.position_max[j]]
            raise LimitError(
                f"{table.cell(k, wanted[j])}: {shown} is {word} the joint's position limits [{allowed[0]:.6g}, {allowed[1]:.6g}] {unit}", sample=k, joint=j
            )
    return poses
