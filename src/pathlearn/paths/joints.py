"""From a TCP path to joint angles at the robot's command period."""

from __future__ import annotations

import numpy as np

from .._validation import as_vector
from ..errors import LimitError
from ..interfaces import JointLimits, TimeSeries
from ..kinematics import Kinematics
from .path import Path

#: Samples per chunk of the unwrapping and the jump check (bounds their temporaries to a few MB).
_CHUNK = 65_536
#: rad, largest change of a joint between two samples that is not a jump through a singularity.
_MAX_STEP = 0.5


def _unwrap_in_place(q: np.ndarray) -> None:
    """``np.unwrap(q, axis=0)`` chunk by chunk, written into ``q``; raise ``LimitError`` at a jump.

    Each chunk is unwrapped behind the previous chunk's last (unwrapped) row, which gives the
    same result as one pass (exactly so for a path of one chunk).
    """
    for lo in range(0, q.shape[0], _CHUNK):
        start = max(lo - 1, 0)
        block = np.unwrap(q[start : lo + _CHUNK], axis=0)
        step = np.abs(np.diff(block, axis=0))
        if step.size and step.max() > _MAX_STEP:
            k, j = np.argwhere(step > _MAX_STEP)[0]
            k += start
            raise LimitError(f"path: joint {j} jumps by {step[k - start, j]:.3f} rad from sample {k} to {k + 1} (the path passes near a singularity)")
        q[start : lo + _CHUNK] = block


def to_joints(path: Path, kinematics: Kinematics, q0=None, *, limits: JointLimits | None = None) -> TimeSeries:
    """Joint angles ``(n_samples, 6)`` rad following ``path``, carrying its period ``path.dt``.

    The result is a :class:`~pathlearn.TimeSeries` (an ndarray with ``.dt``): executing,
    learning or checking it against a robot or model of another period raises a
    :class:`~pathlearn.PeriodError` instead of running the path at the wrong speed.

    Parameters
    ----------
    path : Path
    kinematics : Kinematics
    q0 : (6,) rad, optional
        A configuration on the wanted branch (shoulder, elbow, wrist); the first sample is
        taken nearest to it, later ones continue without jumps. Default: branch (+1, +1, +1).
    limits : JointLimits, optional
        Also check joint speed and acceleration (first and second differences over ``dt``).

    Raises
    ------
    LimitError
        A sample out of reach or outside the joint ranges or limits, naming sample and joint,
        or a jump between consecutive samples (the path crosses a singularity).
    """
    if not isinstance(path, Path):
        raise TypeError(f"path: expected a pathlearn.paths.Path, got {type(path).__name__}")
    if not isinstance(kinematics, Kinematics):
        hint = " (a robot? pass robot.kinematics)" if hasattr(kinematics, "execute") else ""
        raise TypeError(f"kinematics: expected a pathlearn.kinematics.Kinematics{hint}, got {type(kinematics).__name__}")
    if limits is not None and not isinstance(limits, JointLimits):
        raise TypeError(f"limits: expected a pathlearn.JointLimits, got {type(limits).__name__}")
    branch: np.ndarray | tuple[float, float, float]
    if q0 is None:
        branch, q_ref = (1.0, 1.0, 1.0), None
    else:
        q_ref = as_vector("q0", q0, size=6)
        branch = kinematics.branch(q_ref)
    first = kinematics.inverse(path.position[:1], path.rotation[:1], branch=branch, q_ref=q_ref, name="path")
    q = kinematics.inverse(path.position, path.rotation, branch=branch, q_ref=first[0], name="path")
    _unwrap_in_place(q)
    q += first[0] - q[0]
    kinematics.check_range(q, name="path")
    if limits is not None:
        limits.check(q, path.dt, name="path")
    return TimeSeries(q, path.dt)
