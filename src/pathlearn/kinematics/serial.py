"""Forward, differential and inverse kinematics of a six-axis serial arm of revolute joints.

The arm is described by a classical Denavit-Hartenberg table. World frame at the robot's base,
z up, x forward (ROS REP 103), metres and radians; DH frame 0 is the world frame unless a
``base`` transform places it elsewhere. Every function is vectorised over samples: joint angles
come as ``(n_samples, 6)`` (a single ``(6,)`` configuration is also accepted and gives unbatched
results). The frames are computed sample by sample in a compiled kernel, so the memory needed is
that of the results; the inverse works through the samples in chunks.

The inverse is analytic (closed form, eight branches) for the Manutec r3's spherical-wrist DH
layout (:attr:`Kinematics.inverse_method` ``"analytic"``), and numerical for every other arm
(``"numerical"``: Levenberg-Marquardt on the 6-D pose error, compiled, started from ``q_ref``
or from the previous sample's solution).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numba import njit

from .._validation import _numeric, as_rotation, as_rotations, as_signal, as_vector, readonly
from ..errors import LimitError, NonFiniteError, ShapeError

#: |sin q5| below which the wrist counts as singular and joint 4 keeps its reference value.
_WRIST_SINGULAR = 1e-6
#: alpha column of the arm layout the analytic inverse supports (PUMA / Manutec / KUKA style).
_SPHERICAL_WRIST_ALPHA = np.radians([-90.0, 0.0, -90.0, 90.0, -90.0, 0.0])
#: Samples per chunk of the checks and the inverse (bounds their temporary arrays to a few MB).
_CHUNK = 65_536
#: Numerical inverse: largest remaining TCP position error (m, per coordinate) and rotation
#: error (rad, per component of the rotation vector) of a converged solution. (At a singularity,
#: e.g. the arm stretched at the edge of its reach, the error falls only slowly below this.)
IK_TOLERANCE = (1e-10, 1e-10)
#: Numerical inverse: most pose evaluations (trial steps) per sample.
IK_MAX_ITERATIONS = 500
#: Numerical inverse without ``q_ref``: the starts tried for the first sample (rad, 36
#: of them, clipped into the joint ranges): joint 1 at 0 and +-120 deg, joint 2 at -0.8, 0.8
#: and -2.3, joint 3 bent both ways (+-1.2), joint 5 bent both ways (+-0.8), joints 4 and 6 at 0.
#: (From 5000 random configurations of a UR5e each pose was reached from one of them.)
IK_STARTS = np.array([[q1, q2, q3, 0.0, q5, 0.0] for q1 in (0.0, 2.1, -2.1) for q2 in (-0.8, 0.8, -2.3) for q3 in (1.2, -1.2) for q5 in (0.8, -0.8)])
IK_STARTS.setflags(write=False)
_EYE4 = np.eye(4)
_EYE4.setflags(write=False)  # read-only like Kinematics.base: one compiled signature for both


def _batch_q(q) -> tuple[np.ndarray, bool]:
    arr = np.asarray(q, dtype=np.float64)
    if arr.ndim == 1:
        return as_signal("q", arr[None, :], n_joints=6), True
    return as_signal("q", arr, n_joints=6), False


@njit(cache=True)
def _frames_kernel(theta, d, a, alpha, base, tool, tool_rotation, rotate_tool, first, last, out):
    """Frames ``first .. last`` (0 base, 1..6 DH frames, 7 TCP) of every sample into ``out``
    ``(n, last - first + 1, 4, 4)``, for DH angles ``theta`` (n, 6) rad; frame 0 is ``base``
    (4, 4), DH frame i is frame i - 1 times ``Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, the TCP
    the flange moved by ``tool`` and, if ``rotate_tool``, turned by ``tool_rotation``."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    T = np.empty((3, 4))
    new = np.empty((3, 4))
    for k in range(theta.shape[0]):
        T[:] = base[:3, :]
        for f in range(last + 1):
            if 1 <= f <= 6:
                i = f - 1
                ct, st = np.cos(theta[k, i]), np.sin(theta[k, i])
                for r in range(3):
                    new[r, 0] = T[r, 0] * ct + T[r, 1] * st
                    new[r, 1] = (T[r, 1] * ct - T[r, 0] * st) * ca[i] + T[r, 2] * sa[i]
                    new[r, 2] = (T[r, 0] * st - T[r, 1] * ct) * sa[i] + T[r, 2] * ca[i]
                    new[r, 3] = (T[r, 0] * ct + T[r, 1] * st) * a[i] + T[r, 2] * d[i] + T[r, 3]
                T[:] = new
            elif f == 7:
                for r in range(3):
                    T[r, 3] += T[r, 0] * tool[0] + T[r, 1] * tool[1] + T[r, 2] * tool[2]
                if rotate_tool:
                    for r in range(3):
                        for c in range(3):
                            new[r, c] = T[r, 0] * tool_rotation[0, c] + T[r, 1] * tool_rotation[1, c] + T[r, 2] * tool_rotation[2, c]
                    T[:, :3] = new[:, :3]
            if f >= first:
                m = f - first
                out[k, m, :3, :] = T
                out[k, m, 3, :3] = 0.0
                out[k, m, 3, 3] = 1.0


@njit(cache=True)
def _pose_error_kernel(q, theta_offset, d, a, alpha, base, tool, tool_rotation, p_target, R_target, e, J):
    """Pose error ``e`` (6,) of configuration ``q`` (6,) rad against the TCP pose ``p_target``
    (3,) m, ``R_target`` (3, 3): position error (m) and rotation vector of ``R_target R^T``
    (rad, world frame); and the geometric Jacobian ``J`` (6, 6) of the TCP at ``q``."""
    T = np.empty((3, 4))
    new = np.empty((3, 4))
    z = np.empty((6, 3))
    o = np.empty((6, 3))
    T[:] = base[:3, :]
    for i in range(6):
        for r in range(3):
            z[i, r] = T[r, 2]
            o[i, r] = T[r, 3]
        th = q[i] + theta_offset[i]
        ct, st = math.cos(th), math.sin(th)
        ca, sa = math.cos(alpha[i]), math.sin(alpha[i])
        for r in range(3):
            new[r, 0] = T[r, 0] * ct + T[r, 1] * st
            new[r, 1] = (T[r, 1] * ct - T[r, 0] * st) * ca + T[r, 2] * sa
            new[r, 2] = (T[r, 0] * st - T[r, 1] * ct) * sa + T[r, 2] * ca
            new[r, 3] = (T[r, 0] * ct + T[r, 1] * st) * a[i] + T[r, 2] * d[i] + T[r, 3]
        T[:] = new
    p = np.empty(3)
    R = np.empty((3, 3))
    for r in range(3):
        p[r] = T[r, 3] + T[r, 0] * tool[0] + T[r, 1] * tool[1] + T[r, 2] * tool[2]
        for c in range(3):
            R[r, c] = T[r, 0] * tool_rotation[0, c] + T[r, 1] * tool_rotation[1, c] + T[r, 2] * tool_rotation[2, c]
    for r in range(3):
        e[r] = p_target[r] - p[r]
    # rotation vector of M = R_target R^T (the rotation still to go, in the world frame)
    M = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            M[r, c] = R_target[r, 0] * R[c, 0] + R_target[r, 1] * R[c, 1] + R_target[r, 2] * R[c, 2]
    vx, vy, vz = 0.5 * (M[2, 1] - M[1, 2]), 0.5 * (M[0, 2] - M[2, 0]), 0.5 * (M[1, 0] - M[0, 1])
    s = math.sqrt(vx * vx + vy * vy + vz * vz)  # sin of the angle
    c = 0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0)  # cos of the angle
    angle = math.atan2(s, c)
    if s > 1e-6 or (c > 0.0 and s > 0.0):
        f = angle / s
        e[3], e[4], e[5] = f * vx, f * vy, f * vz
    elif c > 0.0:
        e[3], e[4], e[5] = 0.0, 0.0, 0.0
    else:  # near half a turn: u u^T = (sym(M) - c I) / (1 - c), u from its largest diagonal
        j = 0
        for r in range(1, 3):
            if M[r, r] > M[j, j]:
                j = r
        uj = math.sqrt(max((M[j, j] - c) / (1.0 - c), 1e-300))
        u = np.empty(3)
        for r in range(3):
            u[r] = uj if r == j else 0.5 * (M[r, j] + M[j, r]) / ((1.0 - c) * uj)
        if u[0] * vx + u[1] * vy + u[2] * vz < 0.0:
            for r in range(3):
                u[r] = -u[r]
        for r in range(3):
            e[3 + r] = angle * u[r]
    for i in range(6):
        lx, ly, lz = p[0] - o[i, 0], p[1] - o[i, 1], p[2] - o[i, 2]
        J[0, i] = z[i, 1] * lz - z[i, 2] * ly
        J[1, i] = z[i, 2] * lx - z[i, 0] * lz
        J[2, i] = z[i, 0] * ly - z[i, 1] * lx
        J[3, i] = z[i, 0]
        J[4, i] = z[i, 1]
        J[5, i] = z[i, 2]


@njit(cache=True)
def _wrap_near(x, ref):
    """``x`` shifted by a multiple of 2 pi into ``[ref - pi, ref + pi)``."""
    two_pi = 2.0 * math.pi
    v = x - ref + math.pi
    return ref + (v - two_pi * math.floor(v / two_pi)) - math.pi


@njit(cache=True)
def _ik_kernel(theta_offset, d, a, alpha, base, tool, tool_rotation, p_target, R_target, q_start, chained, tol_p, tol_r, max_iter, q_out, residual):
    """Levenberg-Marquardt (damped least squares with adaptive damping, a rejected step halved up
    to three times before the damping grows) on the pose error of every sample; sample k starts from ``q_start[k]``, or with ``chained`` from ``q_out[k - 1]``
    (``q_start[0]`` for the first). Each solution is shifted by multiples of 2 pi to lie within
    pi of its start. Writes ``q_out`` (n, 6) rad and ``residual`` (n, 3): largest position error
    (m), largest rotation-vector component (rad), trial steps (pose evaluations). Returns the first sample that
    does not converge to ``tol_p`` and ``tol_r`` in ``max_iter`` steps, or -1."""
    n = p_target.shape[0]
    q = np.empty(6)
    start = np.empty(6)
    trial = np.empty(6)
    e = np.empty(6)
    e_trial = np.empty(6)
    J = np.empty((6, 6))
    J_trial = np.empty((6, 6))
    A = np.empty((6, 6))
    g = np.empty(6)
    dq = np.empty(6)
    for k in range(n):
        for j in range(6):
            start[j] = q_out[k - 1, j] if (chained and k > 0) else q_start[k, j]
            q[j] = start[j]
        _pose_error_kernel(q, theta_offset, d, a, alpha, base, tool, tool_rotation, p_target[k], R_target[k], e, J)
        cost = 0.0
        for j in range(6):
            cost += e[j] * e[j]
        lam = 1e-6
        steps = 0
        converged = False
        while True:
            err_p = max(abs(e[0]), abs(e[1]), abs(e[2]))
            err_r = max(abs(e[3]), abs(e[4]), abs(e[5]))
            if err_p <= tol_p and err_r <= tol_r:
                converged = True
                break
            if steps >= max_iter or lam > 1e12:
                break
            steps += 1
            # (J^T J + lam I) dq = J^T e, solved by Cholesky (positive definite for lam > 0)
            for r in range(6):
                g[r] = 0.0
                for m in range(6):
                    g[r] += J[m, r] * e[m]
                for c in range(r + 1):
                    acc = 0.0
                    for m in range(6):
                        acc += J[m, r] * J[m, c]
                    A[r, c] = acc
                A[r, r] += lam
            definite = True
            for r in range(6):
                for c in range(r + 1):
                    acc = A[r, c]
                    for m in range(c):
                        acc -= A[r, m] * A[c, m]
                    if r == c:
                        if acc <= 0.0:
                            definite = False
                            break
                        A[r, r] = math.sqrt(acc)
                    else:
                        A[r, c] = acc / A[c, c]
                if not definite:
                    break
            if not definite:  # J^T J singular to rounding at this damping
                lam *= 10.0
                steps += 1
                continue
            for r in range(6):
                acc = g[r]
                for m in range(r):
                    acc -= A[r, m] * dq[m]
                dq[r] = acc / A[r, r]
            for r in range(5, -1, -1):
                acc = dq[r]
                for m in range(r + 1, 6):
                    acc -= A[m, r] * dq[m]
                dq[r] = acc / A[r, r]
            biggest = 0.0
            for j in range(6):
                biggest = max(biggest, abs(dq[j]))
            t = 0.5 / biggest if biggest > 0.5 else 1.0  # at most 0.5 rad per step
            full = t == 1.0
            accepted = False
            for _ in range(4):  # the step, then halved: follows a curved valley near a singularity
                for j in range(6):
                    trial[j] = q[j] + t * dq[j]
                _pose_error_kernel(trial, theta_offset, d, a, alpha, base, tool, tool_rotation, p_target[k], R_target[k], e_trial, J_trial)
                steps += 1
                cost_trial = 0.0
                for j in range(6):
                    cost_trial += e_trial[j] * e_trial[j]
                if cost_trial < cost:
                    accepted = True
                    break
                full = False
                t *= 0.5
            if accepted:
                q[:] = trial
                e[:] = e_trial
                J[:] = J_trial
                cost = cost_trial
                if full:
                    lam = max(0.1 * lam, 1e-18)
            else:
                lam *= 10.0
        for j in range(6):
            q_out[k, j] = _wrap_near(q[j], start[j])
        residual[k, 0] = max(abs(e[0]), abs(e[1]), abs(e[2]))
        residual[k, 1] = max(abs(e[3]), abs(e[4]), abs(e[5]))
        residual[k, 2] = steps
        if not converged:
            return k
    return -1


@dataclass(frozen=True)
class Kinematics:
    """Kinematics of a six-axis serial arm of revolute joints, tool centre point (TCP) included.

    Parameters
    ----------
    d, a, alpha, theta_offset : (6,) m, m, rad, rad
        Classical DH table; joint i's DH angle is ``q[i] + theta_offset[i]``.
    tool_offset : (3,) m
        TCP position in the flange frame (DH frame 6; its z is the axis of joint 6).
    position_min, position_max : (6,) rad or None
        Joint ranges; :meth:`inverse` and :func:`pathlearn.paths.to_joints` check them. Where
        both are given, each minimum must not exceed its maximum.
    base : (4, 4), optional
        Pose of DH frame 0 in the world frame (a rigid transform; default the identity: DH frame
        0 is the world frame). :func:`~pathlearn.kinematics.from_urdf` sets it when joint 1 is
        not the z axis of the URDF's base link.
    tool_rotation : (3, 3), optional
        TCP axes (columns) in the flange frame (default the identity: the TCP frame is the flange
        frame moved by ``tool_offset``). :meth:`forward` reports the TCP's rotation
        ``R_flange @ tool_rotation``; :func:`~pathlearn.kinematics.from_urdf` sets it to the tip
        link's axes.

    Notes
    -----
    :attr:`inverse_method` tells which inverse :meth:`inverse` uses: ``"analytic"`` for the
    spherical-wrist layout of the Manutec r3 (alpha = -90, 0, -90, 90, -90, 0 deg, d2 = d3 = d5
    = 0, a4 = a5 = a6 = 0, zero theta offsets of joints 4-6; any ``base`` and tool), else
    ``"numerical"``.
    """

    d: np.ndarray
    a: np.ndarray
    alpha: np.ndarray
    theta_offset: np.ndarray
    tool_offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    position_min: np.ndarray | None = None
    position_max: np.ndarray | None = None
    base: np.ndarray = field(default_factory=lambda: np.eye(4))
    tool_rotation: np.ndarray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self):
        for name in ("d", "a", "alpha", "theta_offset"):
            object.__setattr__(self, name, readonly(as_vector(name, getattr(self, name), size=6)))
        object.__setattr__(self, "tool_offset", readonly(as_vector("tool_offset", self.tool_offset, size=3)))
        for name in ("position_min", "position_max"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, readonly(as_vector(name, value, size=6, item="joint")))
        if self.position_min is not None and self.position_max is not None:
            crossed = self.position_min > self.position_max
            if crossed.any():
                j = int(np.argmax(crossed))
                raise ValueError(
                    f"position_min, position_max: joint {j} has its minimum {self.position_min[j]:.6g} rad above its maximum {self.position_max[j]:.6g} rad"
                )
        base = _numeric("base", self.base, "a rigid transform (4, 4)")
        if base.shape != (4, 4):
            raise ShapeError(f"base: expected a rigid transform of shape (4, 4), got shape {base.shape}")
        if not np.isfinite(base).all():
            i, k = np.argwhere(~np.isfinite(base))[0]
            raise NonFiniteError(f"base: element [{i}, {k}] is {base[i, k]} (expected a finite number)")
        if np.abs(base[3] - [0.0, 0.0, 0.0, 1.0]).max() > 1e-12:
            raise ValueError(f"base: expected a rigid transform with last row [0, 0, 0, 1], got {base[3].tolist()}")
        as_rotation("base[:3, :3]", base[:3, :3])
        base[3] = [0.0, 0.0, 0.0, 1.0]
        object.__setattr__(self, "base", readonly(base))
        object.__setattr__(self, "tool_rotation", readonly(as_rotation("tool_rotation", self.tool_rotation)))

    # ------------------------------------------------------------------ frames
    @property
    def _moved_base(self) -> bool:
        return not np.array_equal(self.base, np.eye(4))

    @property
    def _rotated_tool(self) -> bool:
        return not np.array_equal(self.tool_rotation, np.eye(3))

    # ------------------------------------------------------------------ forward
    def _frames(self, qb: np.ndarray, first: int, last: int, *, world: bool = True) -> np.ndarray:
        """Frames ``first .. last`` of ``(n, 6)`` rad: ``(n, last - first + 1, 4, 4)``, in the
        world frame (or in DH frame 0 unless ``world``)."""
        out = np.empty((qb.shape[0], last - first + 1, 4, 4))
        base = self.base if world else _EYE4
        _frames_kernel(qb + self.theta_offset, self.d, self.a, self.alpha, base, self.tool_offset, self.tool_rotation, self._rotated_tool, first, last, out)
        return out

    def frames(self, q) -> np.ndarray:
        """Joint frames: ``(n, 8, 4, 4)``: base (DH frame 0), DH frames 1..6, TCP (or ``(8, 4, 4)``
        for a (6,) q), in the world frame."""
        qb, single = _batch_q(q)
        out = self._frames(qb, 0, 7)
        return out[0] if single else out

    def _frame(self, qb: np.ndarray, f: int, with_rotation: bool) -> tuple[np.ndarray, np.ndarray]:
        """Origin ``(n, 3)`` m and rotation ``(n, 3, 3)`` (``(0, 3, 3)`` unless ``with_rotation``)
        of frame ``f``, in chunks."""
        n = qb.shape[0]
        p, R = np.empty((n, 3)), np.empty((n if with_rotation else 0, 3, 3))
        for lo in range(0, n, _CHUNK):
            T = self._frames(qb[lo : lo + _CHUNK], f, f)[:, 0]
            p[lo : lo + _CHUNK] = T[:, :3, 3]
            if with_rotation:
                R[lo : lo + _CHUNK] = T[:, :3, :3]
        return p, R

    def forward(self, q) -> tuple[np.ndarray, np.ndarray]:
        """TCP pose: position ``(n, 3)`` m and rotation ``(n, 3, 3)`` (tool axes as columns)."""
        qb, single = _batch_q(q)
        p, R = self._frame(qb, 7, with_rotation=True)
        return (p[0], R[0]) if single else (p, R)

    def position(self, q) -> np.ndarray:
        """TCP position, ``(n, 3)`` m."""
        qb, single = _batch_q(q)
        p = self._frame(qb, 7, with_rotation=False)[0]
        return p[0] if single else p

    def wrist_centre(self, q) -> np.ndarray:
        """Origin of DH frame 4, ``(n, 3)`` m: the intersection of the wrist axes for a spherical wrist."""
        qb, single = _batch_q(q)
        wc = self._frame(qb, 4, with_rotation=False)[0]
        return wc[0] if single else wc

    def jacobian(self, q) -> np.ndarray:
        """Geometric Jacobian of the TCP in the world frame, ``(n, 6, 6)``.

        Rows 0-2 map joint speeds (rad/s) to linear velocity (m/s), rows 3-5 to angular velocity
        (rad/s).
        """
        T = self.frames(q)
        z = T[..., :7, :3, 2]  # axes of joints 1..6 are the z of frames 0..5
        p = T[..., :7, :3, 3]
        tcp = T[..., 7:8, :3, 3]
        lin = np.cross(z[..., :6, :], tcp - p[..., :6, :])
        J = np.concatenate([lin, z[..., :6, :]], axis=-1)  # (..., 6 joints, 6)
        return np.swapaxes(J, -1, -2).copy()

    # ------------------------------------------------------------------ inverse
    @property
    def inverse_method(self) -> str:
        """``"analytic"`` (closed form, eight branches) for the r3's spherical-wrist DH layout,
        else ``"numerical"`` (Levenberg-Marquardt from ``q_ref``); see :meth:`inverse`."""
        return "analytic" if self._analytic_layout else "numerical"

    def branch(self, q) -> np.ndarray:
        """Branch signs ``(shoulder, elbow, wrist)`` of configurations, ``(n, 3)`` of +-1.

        shoulder: +1 when the wrist centre is in front of joint 1's axis; elbow: sign of
        ``sin(q3 - delta)`` of the planar two-link solution; wrist: sign of ``sin(q5)``.
        For an arm whose :attr:`inverse_method` is ``"numerical"`` there are no branches to
        choose (the solver follows ``q_ref``): every configuration gives ``(1, 1, 1)``, which
        :meth:`inverse` accepts and ignores.
        """
        qb, single = _batch_q(q)
        if not self._analytic_layout:
            out = np.ones((qb.shape[0], 3))
            return out[0] if single else out
        wc = self._frame(qb, 4, with_rotation=False)[0]
        if self._moved_base:
            wc = (wc - self.base[:3, 3]) @ self.base[:3, :3]  # in DH frame 0
        c1, s1 = np.cos(qb[:, 0] + self.theta_offset[0]), np.sin(qb[:, 0] + self.theta_offset[0])
        reach = wc[:, 0] * c1 + wc[:, 1] * s1
        delta = np.arctan2(self.a[2], self.d[3])
        out = np.stack(
            [
                np.where(reach >= 0, 1.0, -1.0),
                np.where(np.sin(qb[:, 2] + self.theta_offset[2] + np.pi / 2 - delta) >= 0, 1.0, -1.0),
                np.where(np.sin(qb[:, 4]) >= 0, 1.0, -1.0),
            ],
            axis=1,
        )
        return out[0] if single else out

    @cached_property
    def _analytic_layout(self) -> bool:
        """The r3's spherical-wrist layout (computed once: the arrays are read-only)."""
        return bool(
            np.allclose(self.alpha, _SPHERICAL_WRIST_ALPHA)
            and np.allclose(self.d[1:3], 0)
            and np.allclose(self.a[3:], 0)
            and np.allclose(self.d[4], 0)
            and np.allclose(self.theta_offset[3:], 0)
        )

    def inverse(self, position, rotation, *, branch=(1, 1, 1), q_ref=None, name: str = "position") -> np.ndarray:
        """Joint angles reaching TCP poses, ``(n, 6)`` rad.

        Analytic for the r3's spherical-wrist layout (:attr:`inverse_method` ``"analytic"``):
        one of eight branches, chosen by ``branch``, every sample solved on its own. Numerical
        for every other arm (``"numerical"``): Levenberg-Marquardt (damped least squares with
        adaptive damping, compiled) on the 6-D pose error (position m, rotation vector rad, world
        frame) until both are within :data:`IK_TOLERANCE`; ``branch`` is checked but ignored,
        the solution is the one the iteration reaches from its start:

        - ``q_ref`` (n, 6): sample k starts from ``q_ref[k]`` (samples independent);
        - ``q_ref`` (6,): sample 0 starts from ``q_ref``, every later sample from the solution of
          the one before (a path is followed without changing branch);
        - no ``q_ref``: sample 0 tries every start of :data:`IK_STARTS` (clipped into the joint
          ranges) and keeps, of the solutions found, one within the joint ranges if any, and of
          these the one farthest from a singularity (largest least singular value of the
          Jacobian); later samples as with a (6,) q_ref.

        Each numerical solution is shifted by multiples of 2 pi to lie within pi of its start.
        The iteration is local: it finds the solution near its start, and a start far from any
        solution, or on the other side of a singularity (wrist: joints 4 and 6 aligned; elbow
        stretched; wrist centre on joint 1's axis), may end in a valley that is no solution,
        which is reported. A path followed sample by sample starts each sample close by (a
        path through the wrist singularity is followed).

        Parameters
        ----------
        position : (n, 3) m
        rotation : (n, 3, 3) or (3, 3), tool axes as columns; each a rotation matrix
            (orthonormal to :data:`ROTATION_TOLERANCE`, det +1)
        branch : (3,) of +-1
            ``(shoulder, elbow, wrist)`` as returned by :meth:`branch` (analytic inverse only).
        q_ref : (6,) or (n, 6) rad, optional
            Analytic: each joint is shifted by multiples of 2 pi to lie nearest to it, and at the
            wrist singularity (``sin q5 = 0``) joint 4 keeps its value. Numerical: the start.
        name : str
            What the poses are called in reach and range errors.

        Raises
        ------
        ShapeError, NonFiniteError, ValueError
            A malformed argument, naming it and the first bad sample (from 0).
        LimitError
            A pose out of reach (analytic), a sample where the numerical solver does not
            converge (out of reach, or too far from its start), or a solution outside the
            joint ranges, naming the sample (and joint).
        """
        p = _numeric("position", position, "positions (n_samples, 3)")
        if p.ndim != 2 or p.shape[1] != 3:
            raise ShapeError(f"position: expected shape (n_samples, 3), got {p.shape}")
        n = p.shape[0]
        bad = ~np.isfinite(p)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            raise NonFiniteError(f"position: sample {k}, coordinate {j} is {p[k, j]} (expected a finite number)")
        R = as_rotations("rotation", rotation, n)
        signs = as_vector("branch", branch, size=3)
        if not np.all(np.abs(signs) == 1.0):
            raise ValueError(f"branch: expected three signs +1 or -1 (shoulder, elbow, wrist), got {signs.tolist()}")
        ref_single = q_ref is not None and np.ndim(q_ref) == 1
        if q_ref is not None:
            if ref_single:
                q_ref = np.broadcast_to(as_vector("q_ref", q_ref, size=6), (n, 6))
            else:
                q_ref = as_signal("q_ref", q_ref, n_joints=6)
                if q_ref.shape[0] != n:
                    raise ShapeError(f"q_ref: expected shape (6,) or ({n}, 6) like position, got {q_ref.shape}")
        analytic = self._analytic_layout
        q = np.empty((n, 6))
        for lo in range(0, n, _CHUNK):
            hi = min(lo + _CHUNK, n)
            ref = None if q_ref is None else q_ref[lo:hi]
            if analytic:
                q[lo:hi] = self._inverse_chunk(p[lo:hi], R[lo:hi], signs, ref, lo, name)
            else:
                previous = None if lo == 0 else q[lo - 1]
                q[lo:hi] = self._numerical_chunk(p[lo:hi], R[lo:hi], ref, previous, q_ref is None or ref_single, lo, name)
        self.check_range(q, name=name)
        return q

    def _numerical_chunk(self, p, R, q_ref, previous, chained: bool, offset: int, name: str) -> np.ndarray:
        """Numerical :meth:`inverse` of validated poses ``p`` (b, 3), ``R`` (b, 3, 3), samples
        ``offset`` on. ``chained``: sample ``offset`` starts from ``previous`` (the solution of
        sample ``offset - 1``), else from ``q_ref[0]``, else from the best solution found from
        :data:`IK_STARTS`; later ones from their predecessor. Otherwise each from its ``q_ref``."""
        args = (self.theta_offset, self.d, self.a, self.alpha, self.base, self.tool_offset, self.tool_rotation)
        # writable C arrays throughout: numba compiles one signature per layout and writability
        R = np.require(R, dtype=np.float64, requirements=["C", "W"])
        if not chained:
            start, first_from = np.array(q_ref, dtype=np.float64), "its q_ref"
        elif previous is not None:
            start, first_from = np.array(previous[None], dtype=np.float64), f"the solution of sample {offset - 1}"
        elif q_ref is not None:
            start, first_from = np.array(q_ref[:1], dtype=np.float64), "q_ref"
        else:
            start, first_from = self._search_start(p[0], R[0], offset, name), "its start"
        q, residual = np.empty((p.shape[0], 6)), np.empty((p.shape[0], 3))
        k = _ik_kernel(*args, p, R, start, chained, *IK_TOLERANCE, IK_MAX_ITERATIONS, q, residual)
        if k >= 0:
            origin = f"the solution of sample {k + offset - 1}" if chained and k > 0 else first_from
            raise LimitError(
                f"{name}: sample {k + offset} at {np.round(p[k], 4).tolist()} m: the numerical inverse kinematics did not converge from "
                f"{origin} (remaining error {residual[k, 0]:.3g} m, {residual[k, 1]:.3g} rad after {int(residual[k, 2])} steps): "
                "the pose is out of reach, or too far from the start (give q_ref nearer to it; along a path: the branch may end at a singularity)"
            )
        return q

    def _search_start(self, p, R, offset: int, name: str) -> np.ndarray:
        """``(1, 6)``: a solution for pose ``p``, ``R`` from the starts of :data:`IK_STARTS`
        (clipped into the joint ranges): of those found, one within the joint ranges if any, and
        of these the one farthest from a singularity (largest least singular value of the Jacobian)."""
        args = (self.theta_offset, self.d, self.a, self.alpha, self.base, self.tool_offset, self.tool_rotation)
        starts = IK_STARTS
        if self.position_min is not None:
            starts = np.maximum(starts, self.position_min)
        if self.position_max is not None:
            starts = np.minimum(starts, self.position_max)
        q, residual = np.empty((1, 6)), np.empty((1, 3))
        best, best_score = None, (False, -1.0)
        for s in starts:
            if _ik_kernel(*args, p[None].copy(), R[None].copy(), s[None].copy(), False, *IK_TOLERANCE, IK_MAX_ITERATIONS, q, residual) < 0:
                inside = (self.position_min is None or bool(np.all(q[0] >= self.position_min))) and (
                    self.position_max is None or bool(np.all(q[0] <= self.position_max))
                )
                score = (inside, float(np.linalg.svd(self.jacobian(q[0]), compute_uv=False)[-1]))
                if score > best_score:
                    best, best_score = q.copy(), score
        if best is None:
            raise LimitError(
                f"{name}: sample {offset} at {np.round(p, 4).tolist()} m: the numerical inverse kinematics converged from none of its "
                f"{len(starts)} starts (pathlearn.kinematics.serial.IK_STARTS): the pose is out of reach, or give q_ref near a solution"
            )
        return best

    def _inverse_chunk(self, p, R, signs, q_ref, offset: int, name: str) -> np.ndarray:
        """:meth:`inverse` of validated poses ``p`` (b, 3), ``R`` (b, 3, 3), samples ``offset`` on."""
        s_sh, s_el, s_wr = signs
        b = p.shape[0]
        d1, a1, a2, a3, d4, d6 = self.d[0], self.a[0], self.a[1], self.a[2], self.d[3], self.d[5]
        o = self.theta_offset
        world_p = p
        if self._moved_base:  # the TCP pose in DH frame 0
            p = (p - self.base[:3, 3]) @ self.base[:3, :3]
            R = np.einsum("ji,njk->nik", self.base[:3, :3], R)
        if self._rotated_tool:  # the flange's rotation
            R = np.einsum("nij,kj->nik", R, self.tool_rotation)
        # wrist centre: TCP minus the flange-to-TCP offset and d6 along the tool z axis
        flange_to_tcp = self.tool_offset + np.array([0.0, 0.0, d6])
        wc = p - np.einsum("nij,j->ni", R, flange_to_tcp)

        q = np.zeros((b, 6))
        horiz = np.hypot(wc[:, 0], wc[:, 1])
        q[:, 0] = np.arctan2(s_sh * wc[:, 1], s_sh * wc[:, 0]) - o[0]
        rho = s_sh * horiz - a1  # planar coordinates of the wrist centre from the shoulder
        eta = wc[:, 2] - d1
        L = np.hypot(a3, d4)
        delta = np.arctan2(a3, d4)
        cos_psi = (rho**2 + eta**2 - a2**2 - L**2) / (2 * a2 * L)
        unreachable = np.abs(cos_psi) > 1 + 1e-12
        if unreachable.any():
            k = int(np.argmax(unreachable))
            raise LimitError(f"{name}: sample {k + offset} at {np.round(world_p[k], 4).tolist()} m is out of the arm's reach")
        psi = s_el * np.arccos(np.clip(cos_psi, -1.0, 1.0))
        # direction angles are measured from the shoulder's 'up' towards 'forward'
        q2_dir = np.arctan2(rho, eta) - np.arctan2(L * np.sin(psi), a2 + L * np.cos(psi))
        q[:, 1] = q2_dir - (o[1] + np.pi / 2)
        q[:, 2] = psi + delta - (o[2] + np.pi / 2)

        R03 = self._frames(q, 3, 3, world=False)[:, 0, :3, :3]  # in DH frame 0; q4..q6 still zero
        # R36 = R03^T R06 = Rz(q4) Ry(-q5) Rz(q6) for this wrist layout
        R36 = np.einsum("nji,njk->nik", R03, R)
        c5 = R36[:, 2, 2]
        # |sin q5| from the off-diagonal terms: sqrt(1 - c5²) cannot resolve it below 1e-8
        s5 = s_wr * np.hypot(R36[:, 0, 2], R36[:, 1, 2])
        singular = np.abs(s5) < _WRIST_SINGULAR
        safe = np.where(singular, 1.0, s5)
        q[:, 3] = np.arctan2(-R36[:, 1, 2] / safe, -R36[:, 0, 2] / safe)
        q[:, 4] = np.arctan2(s5, c5)
        q[:, 5] = np.arctan2(-R36[:, 2, 1] / safe, R36[:, 2, 0] / safe)
        if singular.any():
            # only q4 + q6 (c5 = 1) or q4 - q6 (c5 = -1) is defined: keep q4 from the reference
            q4 = q_ref[singular, 3] if q_ref is not None else np.zeros(int(singular.sum()))
            phi = np.arctan2(R36[singular, 1, 0], R36[singular, 0, 0])
            q[singular, 3] = q4
            q[singular, 5] = np.where(c5[singular] > 0, phi - q4, q4 - phi)
        if q_ref is not None:
            q = q_ref + np.remainder(q - q_ref + np.pi, 2 * np.pi) - np.pi
        return q

    def check_range(self, q: np.ndarray, *, name: str) -> None:
        """Raise ``LimitError`` naming the first sample and joint outside the joint ranges."""
        for bound, sign, word in ((self.position_min, -1.0, "below"), (self.position_max, 1.0, "above")):
            if bound is None:
                continue
            for lo in range(0, q.shape[0], _CHUNK):
                bad = sign * (q[lo : lo + _CHUNK] - bound) > 1e-9
                if bad.any():
                    k, j = np.argwhere(bad)[0]
                    k += lo
                    raise LimitError(f"{name}: sample {k}, joint {j} needs {q[k, j]:.4f} rad, {word} its range limit {bound[j]:.4f} rad")
