"""Error criteria of the paper's Table 1: joint, Cartesian pose, path and trailing errors.

Definitions, for desired joint angles ``q_des`` and actual ones ``q_actual`` sampled at the same
instants (``(n_samples, n_joints)`` rad) and the TCP positions ``p_des``, ``p_act`` they give
through the forward kinematics:

- joint pose error ``|q_des - q_actual|`` per joint, rad;
- Cartesian pose error ``|p_act(k) - p_des(k)|``, m: the distance between the desired and the
  actual TCP at the same instant;
- path error, m: the distance of ``p_act(k)`` from the desired curve (the part of the pose error
  normal to the motion); the curve is the desired joint trajectory interpolated by cubic splines
  (``refine`` points per sample) and mapped through the kinematics, searched within ``window``
  samples of k;
- trailing error, m: the distance along the motion, ``|p_des(k) - f(k)|`` with ``f(k)`` the
  point of the curve nearest to ``p_act(k)``. A pure time lag on a circle is all trailing error
  and no path error.

Means and maxima are over all samples given.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from ._validation import as_count, as_signal, readonly
from .errors import ShapeError


@dataclass(frozen=True)
class PathErrors:
    """Per-sample errors and their means and maxima (SI units: rad and m).

    Attributes
    ----------
    joint : (n_samples, n_joints) rad
    pose, path, trailing : (n_samples,) m
    """

    joint: np.ndarray
    pose: np.ndarray
    path: np.ndarray
    trailing: np.ndarray

    def __post_init__(self):
        for name in ("joint", "pose", "path", "trailing"):
            object.__setattr__(self, name, readonly(getattr(self, name)))

    @property
    def joint_mean(self) -> np.ndarray:
        """(n_joints,) rad."""
        return self.joint.mean(axis=0)

    @property
    def joint_max(self) -> np.ndarray:
        """(n_joints,) rad."""
        return self.joint.max(axis=0)

    pose_mean = property(lambda self: float(self.pose.mean()), doc="m")
    pose_max = property(lambda self: float(self.pose.max()), doc="m")
    path_mean = property(lambda self: float(self.path.mean()), doc="m")
    path_max = property(lambda self: float(self.path.max()), doc="m")
    trailing_mean = property(lambda self: float(self.trailing.mean()), doc="m")
    trailing_max = property(lambda self: float(self.trailing.max()), doc="m")

    def table(self, statistic: str = "mean") -> dict[str, float]:
        """The paper's nine criteria in its units: ``joint1_mrad`` ... ``pose_mm``, ``path_mm``, ``trailing_mm``."""
        if statistic not in ("mean", "max"):
            raise ValueError(f"statistic: expected 'mean' or 'max', got {statistic!r}")
        joint = self.joint_mean if statistic == "mean" else self.joint_max
        out = {f"joint{j + 1}_mrad": float(v) * 1e3 for j, v in enumerate(joint)}
        for name in ("pose", "path", "trailing"):
            out[f"{name}_mm"] = float(getattr(self, f"{name}_{statistic}")) * 1e3
        return out


def _curve_distance(curve: np.ndarray, points: np.ndarray, centre: np.ndarray, half_width: int) -> tuple[np.ndarray, np.ndarray]:
    """Distance of each point to the polyline ``curve`` (M, 3), searched over segments
    ``centre[k] - half_width ... centre[k] + half_width``; returns distances and foot points."""
    n_seg = curve.shape[0] - 1
    dist = np.empty(points.shape[0])
    foot = np.empty_like(points)
    offsets = np.arange(-half_width, half_width + 1)
    for lo in range(0, points.shape[0], 256):
        hi = min(lo + 256, points.shape[0])
        seg = np.clip(centre[lo:hi, None] + offsets, 0, n_seg - 1)  # (b, w)
        a, b = curve[seg], curve[seg + 1]
        ab = b - a
        x = points[lo:hi, None, :]
        t = np.clip(np.einsum("bwi,bwi->bw", x - a, ab) / np.maximum(np.einsum("bwi,bwi->bw", ab, ab), 1e-300), 0.0, 1.0)
        f = a + t[..., None] * ab
        d = np.linalg.norm(x - f, axis=2)
        best = np.argmin(d, axis=1)
        rows = np.arange(hi - lo)
        dist[lo:hi] = d[rows, best]
        foot[lo:hi] = f[rows, best]
    return dist, foot


def path_errors(kinematics, q_des, q_actual, *, window: int = 64, refine: int = 8) -> PathErrors:
    """Error criteria of ``q_actual`` against ``q_des``, both ``(n_samples, n_joints)`` rad.

    Parameters
    ----------
    kinematics : Kinematics, gives the TCP position for joint angles
    q_des, q_actual : (n_samples, n_joints) rad, at the same instants
    window : int, samples either side of k in which the nearest curve point is searched
    refine : int, spline points per sample for the desired curve

    Returns
    -------
    PathErrors
    """
    q_des = as_signal("q_des", q_des, min_samples=2)
    q_actual = as_signal("q_actual", q_actual, n_joints=q_des.shape[1])
    if q_actual.shape != q_des.shape:
        raise ShapeError(f"q_actual: expected shape {q_des.shape} like q_des, got {q_actual.shape}")
    window = as_count("window", window, minimum=1)
    refine = as_count("refine", refine, minimum=1)
    n = q_des.shape[0]
    p_des = kinematics.position(q_des)
    p_act = kinematics.position(q_actual)
    s = np.arange((n - 1) * refine + 1) / refine
    q_fine = CubicSpline(np.arange(n), q_des, axis=0)(s)
    curve = kinematics.position(q_fine)
    path, foot = _curve_distance(curve, p_act, np.arange(n) * refine, window * refine)
    return PathErrors(
        joint=np.abs(q_des - q_actual),
        pose=np.linalg.norm(p_act - p_des, axis=1),
        path=path,
        trailing=np.linalg.norm(p_des - foot, axis=1),
    )
