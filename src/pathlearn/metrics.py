"""Error criteria of the paper's Table 1: joint, Cartesian pose, path and trailing errors.

Definitions, for desired joint angles ``q_des`` and actual ones ``q_actual`` sampled at the same
instants (``(n_samples, n_joints)`` rad) and the TCP positions ``p_des``, ``p_act`` they give
through the forward kinematics:

- joint pose error ``|q_des - q_actual|`` per joint, rad;
- Cartesian pose error ``|p_act(k) - p_des(k)|``, m: the distance between the desired and the
  actual TCP at the same instant;
- path error, m: the distance of ``p_act(k)`` from the desired curve (the part of the pose error
  normal to the motion); the curve is the desired joint trajectory interpolated by not-a-knot
  cubic splines (``refine`` points per sample) and mapped through the kinematics, searched
  within ``window`` samples of k;
- trailing error, m: the distance along the motion, ``|p_des(k) - f(k)|`` with ``f(k)`` the
  point of the curve nearest to ``p_act(k)``. A pure time lag on a circle is all trailing error
  and no path error.

Means and maxima are over all samples given.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ._validation import as_count, as_signal, carried_period, check_period, readonly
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


#: Samples per block of the nearest-point search: the refined curve of one block (plus the
#: window either side) is all that is held in memory, a few MB.
_BLOCK = 4096


@njit(cache=True)
def _spline_curvatures(y):
    """Second derivatives ``(n, n_joints)`` at the knots of the not-a-knot cubic spline through
    ``y`` ``(n, n_joints)`` at unit spacing (scipy's ``CubicSpline`` default: a parabola for 3
    knots, a line for 2). With unit spacing not-a-knot gives ``M_1 = y_0 - 2 y_1 + y_2`` (and
    alike at the end); the rows ``M_(i-1) + 4 M_i + M_(i+1) = 6 (y_(i-1) - 2 y_i + y_(i+1))``,
    i = 2 .. n - 3, are a tridiagonal system, solved by forward sweep and back substitution."""
    n, m = y.shape
    M = np.zeros((n, m))
    if n == 3:
        for c in range(m):
            M[:, c] = y[0, c] - 2.0 * y[1, c] + y[2, c]
    if n < 4:
        return M
    scale = np.empty(n)  # the sweep's super-diagonal 1 / pivot, the same for every joint
    for c in range(m):
        M[1, c] = y[0, c] - 2.0 * y[1, c] + y[2, c]
        M[n - 2, c] = y[n - 3, c] - 2.0 * y[n - 2, c] + y[n - 1, c]
        for i in range(2, n - 2):
            r = 6.0 * (y[i - 1, c] - 2.0 * y[i, c] + y[i + 1, c])
            if i == 2:
                r -= M[1, c]
            if i == n - 3:
                r -= M[n - 2, c]
            pivot = 4.0 if i == 2 else 4.0 - scale[i - 1]
            scale[i] = 1.0 / pivot
            M[i, c] = (r if i == 2 else r - M[i - 1, c]) / pivot
        for i in range(n - 4, 1, -1):
            M[i, c] -= scale[i] * M[i + 1, c]
        M[0, c] = 2.0 * M[1, c] - M[2, c]
        M[n - 1, c] = 2.0 * M[n - 2, c] - M[n - 3, c]
    return M


@njit(cache=True)
def _spline_points(y, M, first, stop, refine):
    """Spline values ``(stop - first, n_joints)`` at ``s = m / refine`` for ``m = first .. stop - 1``:
    on knot interval i at ``t = s - i``, ``(1 - t) y_i + t y_(i+1) + ((1 - t)^3 - (1 - t)) M_i / 6
    + (t^3 - t) M_(i+1) / 6``."""
    out = np.empty((stop - first, y.shape[1]))
    for m in range(first, stop):
        i = min(m // refine, y.shape[0] - 2)
        t = (m - i * refine) / refine
        u = 1.0 - t
        for c in range(y.shape[1]):
            out[m - first, c] = u * y[i, c] + t * y[i + 1, c] + ((u**3 - u) * M[i, c] + (t**3 - t) * M[i + 1, c]) / 6.0
    return out


@njit(cache=True)
def _scan(curve, start, point, g_from, g_to, best, best_g, foot):
    """Segments ``g_from .. g_to`` of ``curve`` (point 0 is curve point ``start``) against ``point``:
    the nearest so far as ``(distance, segment)``, its foot point in ``foot``; ties go to the lower segment."""
    x, y, z = point[0], point[1], point[2]
    for g in range(g_from, g_to + 1):
        a = g - start
        ax, ay, az = curve[a, 0], curve[a, 1], curve[a, 2]
        ux, uy, uz = curve[a + 1, 0] - ax, curve[a + 1, 1] - ay, curve[a + 1, 2] - az
        t = ((x - ax) * ux + (y - ay) * uy + (z - az) * uz) / max(ux * ux + uy * uy + uz * uz, 1e-300)
        t = min(max(t, 0.0), 1.0)
        fx, fy, fz = ax + t * ux, ay + t * uy, az + t * uz
        d = np.sqrt((x - fx) ** 2 + (y - fy) ** 2 + (z - fz) ** 2)
        if d < best or (d == best and g < best_g):
            best, best_g = d, g
            foot[0], foot[1], foot[2] = fx, fy, fz
    return best, best_g


@njit(cache=True)
def _nearest(curve, start, refine, window, n_seg, points, k0, p_des, path, trailing):
    """Distance ``path[b]`` of ``points[b]`` (sample ``k = k0 + b``) from the polyline ``curve``
    (its point 0 is curve point ``start``, a knot), over segments ``(k - window) refine ..
    (k + window) refine`` clipped to ``0 .. n_seg - 1``; ``trailing[b] = |p_des[k] - foot|``.

    The ``refine`` segments of each knot interval are skipped together when their bounding
    sphere lies farther than the best distance so far, which is exact (no closer segment is
    skipped). The first guess is the interval after the previous sample's nearest one."""
    n_groups = (curve.shape[0] - 1) // refine
    group0 = start // refine
    centre = np.empty((n_groups, 3))
    radius = np.zeros(n_groups)
    for j in range(n_groups):
        for c in range(3):
            lo, hi = np.inf, -np.inf
            for r in range(j * refine, (j + 1) * refine + 1):
                lo, hi = min(lo, curve[r, c]), max(hi, curve[r, c])
            centre[j, c] = 0.5 * (lo + hi)
        for r in range(j * refine, (j + 1) * refine + 1):
            e = (curve[r, 0] - centre[j, 0]) ** 2 + (curve[r, 1] - centre[j, 1]) ** 2 + (curve[r, 2] - centre[j, 2]) ** 2
            radius[j] = max(radius[j], np.sqrt(e))
    foot = np.empty(3)
    guess = min(k0 * refine, n_seg - 1) // refine
    for b in range(points.shape[0]):
        k = k0 + b
        g_lo, g_hi = max(0, (k - window) * refine), min(n_seg - 1, (k + window) * refine)
        guess = min(max(guess, g_lo // refine), g_hi // refine)
        best, best_g = _scan(curve, start, points[b], max(g_lo, guess * refine), min(g_hi, guess * refine + refine - 1), np.inf, -1, foot)
        for grp in range(g_lo // refine, g_hi // refine + 1):
            j = grp - group0
            e = (points[b, 0] - centre[j, 0]) ** 2 + (points[b, 1] - centre[j, 1]) ** 2 + (points[b, 2] - centre[j, 2]) ** 2
            if np.sqrt(e) - radius[j] <= best + 1e-12:
                best, best_g = _scan(curve, start, points[b], max(g_lo, grp * refine), min(g_hi, grp * refine + refine - 1), best, best_g, foot)
        path[b] = best
        trailing[b] = np.sqrt((p_des[k, 0] - foot[0]) ** 2 + (p_des[k, 1] - foot[1]) ** 2 + (p_des[k, 2] - foot[2]) ** 2)
        guess = best_g // refine + 1


def path_errors(kinematics, q_des, q_actual, *, p_actual=None, window: int = 64, refine: int = 8) -> PathErrors:
    """Error criteria of ``q_actual`` against ``q_des``, both ``(n_samples, n_joints)`` rad.

    Time and memory grow linearly with ``n_samples`` (the refined curve is built and searched
    block by block), about 250 bytes per sample and joint.

    Parameters
    ----------
    kinematics : Kinematics, gives the TCP position for joint angles
    q_des, q_actual : (n_samples, n_joints) rad, at the same instants
    p_actual : (n_samples, 3) m, optional
        The TCP positions measured by an external sensor (e.g. :func:`pathlearn.sensing.align`'s,
        gaps filled): the Cartesian errors are then of these instead of ``kinematics.position(q_actual)``.
    window : int, samples either side of k in which the nearest curve point is searched
    refine : int, spline points per sample for the desired curve

    Returns
    -------
    PathErrors
    """
    if not callable(getattr(kinematics, "position", None)):
        hint = " (a robot? pass robot.kinematics)" if hasattr(kinematics, "execute") else ""
        raise TypeError(f"kinematics: expected a pathlearn.kinematics.Kinematics (with position(q)){hint}, got {type(kinematics).__name__}")
    period = carried_period(q_des)
    if period is not None:
        check_period("q_actual", q_actual, period, owner="q_des.dt")
    q_des = as_signal("q_des", q_des, min_samples=2)
    q_actual = as_signal("q_actual", q_actual, n_joints=q_des.shape[1])
    if q_actual.shape != q_des.shape:
        raise ShapeError(f"q_actual: expected shape {q_des.shape} like q_des, got {q_actual.shape}")
    window = as_count("window", window, minimum=1)
    refine = as_count("refine", refine, minimum=1)
    p_des = np.ascontiguousarray(kinematics.position(q_des), dtype=np.float64)
    if p_actual is None:
        p_act = np.ascontiguousarray(kinematics.position(q_actual), dtype=np.float64)
    else:
        p_act = as_signal("p_actual", p_actual, n_joints=3, column="coordinate")
        if p_act.shape[0] != q_des.shape[0]:
            raise ShapeError(f"p_actual: expected {q_des.shape[0]} rows like q_des, got {p_act.shape[0]}")
    path, trailing = _curve_errors(kinematics, q_des, p_act, p_des, window, refine)
    joint = np.abs(np.subtract(q_des, q_actual, out=q_actual), out=q_actual)  # q_actual is our own copy
    return PathErrors(joint=joint, pose=np.linalg.norm(p_act - p_des, axis=1), path=path, trailing=trailing)


def _curve_errors(kinematics, q_des, p_act, p_des, window: int, refine: int) -> tuple[np.ndarray, np.ndarray]:
    """Path and trailing errors ``(n,)`` m, the refined curve built and searched block by block."""
    n = q_des.shape[0]
    M = _spline_curvatures(q_des)
    path, trailing = np.empty(n), np.empty(n)
    for lo in range(0, n, _BLOCK):
        hi = min(lo + _BLOCK, n)
        first, last = max(0, lo - window), min(n - 2, hi - 1 + window)  # knot intervals searched
        start = first * refine
        curve = kinematics.position(_spline_points(q_des, M, start, (last + 1) * refine + 1, refine))
        _nearest(np.ascontiguousarray(curve, dtype=np.float64), start, refine, window, (n - 1) * refine, p_act[lo:hi], lo, p_des, path[lo:hi], trailing[lo:hi])
    return path, trailing
