"""Analysis of the demo's errors: where a run that falls short of the paper carries its error."""

from __future__ import annotations

import numpy as np

from ..metrics import PathErrors
from .results import Diagnosis

#: Command samples before and after a joint's direction reversal counted as near it (40 and 80 ms at 8 ms).
REVERSAL_BEFORE, REVERSAL_AFTER = 5, 10


def diagnose(kinematics, q_des: np.ndarray, err: PathErrors) -> Diagnosis:
    """Which joint, which quarter of the run and which effect carry the errors ``err`` of a run
    along ``q_des`` (N, n_joints) rad: the joint with the largest mean error, its error near its
    direction reversals (where Coulomb friction and stiction change sign) and elsewhere, and the
    mean pose error per quarter of the run."""
    joint = int(np.argmax(err.joint_mean))
    quarters = np.array_split(np.arange(err.pose.size), 4)
    worst = max(quarters, key=lambda idx: err.pose[idx].mean())
    speed = np.gradient(q_des[:, joint])
    moving = np.flatnonzero(np.abs(speed) > 1e-9)
    reversals = np.flatnonzero(np.diff(np.sign(speed[moving])) != 0)
    near = np.zeros(err.pose.size, dtype=bool)
    for k in moving[reversals]:
        near[max(k - REVERSAL_BEFORE, 0) : k + REVERSAL_AFTER] = True
    both = near.any() and (~near).any()
    return Diagnosis(
        joint=joint,
        joint_mean_rad=float(err.joint_mean[joint]),
        reversals=int(reversals.size),
        near_reversals_rad=float(err.joint[near, joint].mean()) if both else None,
        elsewhere_rad=float(err.joint[~near, joint].mean()) if both else None,
        quarter_pose_m=tuple(float(err.pose[idx].mean()) for idx in quarters),
        worst_quarter_tcp_m=tuple(float(v) for v in kinematics.position(q_des[worst]).mean(axis=0)),
    )
