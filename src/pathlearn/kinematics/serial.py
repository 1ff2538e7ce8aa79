"""Forward, differential and inverse kinematics of a six-axis arm with a spherical wrist.

The arm is described by a classical Denavit-Hartenberg table. World frame at the robot's base,
z up, x forward (ROS REP 103), metres and radians. Every function is vectorised over samples:
joint angles come as ``(n_samples, 6)`` (a single ``(6,)`` configuration is also accepted and
gives unbatched results). The frames are computed sample by sample in a compiled kernel, so the
memory needed is that of the results; the inverse works through the samples in chunks.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .._validation import _numeric, as_rotations, as_signal, as_vector, readonly
from ..errors import LimitError, NonFiniteError, ShapeError

#: |sin q5| below which the wrist counts as singular and joint 4 keeps its reference value.
_WRIST_SINGULAR = 1e-6
#: alpha column of the arm layout the analytic inverse supports (PUMA / Manutec / KUKA style).
_SPHERICAL_WRIST_ALPHA = np.radians([-90.0, 0.0, -90.0, 90.0, -90.0, 0.0])
#: Samples per chunk of the checks and the inverse (bounds their temporary arrays to a few MB).
_CHUNK = 65_536


def _batch_q(q) -> tuple[np.ndarray, bool]:
    arr = np.asarray(q, dtype=np.float64)
    if arr.ndim == 1:
        return as_signal("q", arr[None, :], n_joints=6), True
    return as_signal("q", arr, n_joints=6), False


@njit(cache=True)
def _frames_kernel(theta, d, a, alpha, tool, first, last, out):
    """Frames ``first .. last`` (0 base, 1..6 DH frames, 7 TCP) of every sample into ``out``
    ``(n, last - first + 1, 4, 4)``, for DH angles ``theta`` (n, 6) rad; DH frame i is frame
    i - 1 times ``Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, the TCP the flange moved by ``tool``."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    T = np.empty((3, 4))
    new = np.empty((3, 4))
    for k in range(theta.shape[0]):
        T[:] = 0.0
        T[0, 0] = T[1, 1] = T[2, 2] = 1.0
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
            if f >= first:
                m = f - first
                out[k, m, :3, :] = T
                out[k, m, 3, :3] = 0.0
                out[k, m, 3, 3] = 1.0


@dataclass(frozen=True)
class Kinematics:
    """Kinematics of a six-axis arm with a spherical wrist, tool centre point (TCP) included.

    Parameters
    ----------
    d, a, alpha, theta_offset : (6,) m, m, rad, rad
        Classical DH table; joint i's DH angle is ``q[i] + theta_offset[i]``.
    tool_offset : (3,) m
        TCP position in the flange frame (DH frame 6; its z is the axis of joint 6).
    position_min, position_max : (6,) rad or None
        Joint ranges; :meth:`inverse` and :func:`pathlearn.paths.to_joints` check them.
    """

    d: np.ndarray
    a: np.ndarray
    alpha: np.ndarray
    theta_offset: np.ndarray
    tool_offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    position_min: np.ndarray | None = None
    position_max: np.ndarray | None = None

    def __post_init__(self):
        for name in ("d", "a", "alpha", "theta_offset"):
            object.__setattr__(self, name, readonly(as_vector(name, getattr(self, name), size=6)))
        object.__setattr__(self, "tool_offset", readonly(as_vector("tool_offset", self.tool_offset, size=3)))
        for name in ("position_min", "position_max"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, readonly(as_vector(name, value, size=6)))

    # ------------------------------------------------------------------ forward
    def _frames(self, qb: np.ndarray, first: int, last: int) -> np.ndarray:
        """Frames ``first .. last`` of ``(n, 6)`` rad: ``(n, last - first + 1, 4, 4)``."""
        out = np.empty((qb.shape[0], last - first + 1, 4, 4))
        _frames_kernel(qb + self.theta_offset, self.d, self.a, self.alpha, self.tool_offset, first, last, out)
        return out

    def frames(self, q) -> np.ndarray:
        """Joint frames: ``(n, 8, 4, 4)``: base, DH frames 1..6, TCP (or ``(8, 4, 4)`` for a (6,) q)."""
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
        """Intersection of the wrist axes, ``(n, 3)`` m."""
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
    def branch(self, q) -> np.ndarray:
        """Branch signs ``(shoulder, elbow, wrist)`` of configurations, ``(n, 3)`` of +-1.

        shoulder: +1 when the wrist centre is in front of joint 1's axis; elbow: sign of
        ``sin(q3 - delta)`` of the planar two-link solution; wrist: sign of ``sin(q5)``.
        """
        qb, single = _batch_q(q)
        self._check_inverse_layout()
        wc = self.wrist_centre(qb)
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

    def _check_inverse_layout(self):
        ok = (
            np.allclose(self.alpha, _SPHERICAL_WRIST_ALPHA)
            and np.allclose(self.d[1:3], 0)
            and np.allclose(self.a[3:], 0)
            and np.allclose(self.d[4], 0)
            and np.allclose(self.theta_offset[3:], 0)
        )
        if not ok:
            raise ValueError(
                "inverse kinematics: the analytic solution needs a spherical-wrist DH layout "
                "(alpha = -90, 0, -90, 90, -90, 0 deg, d2 = d3 = d5 = 0, a4 = a5 = a6 = 0)"
            )

    def inverse(self, position, rotation, *, branch=(1, 1, 1), q_ref=None, name: str = "position") -> np.ndarray:
        """Joint angles reaching TCP poses, ``(n, 6)`` rad, for one branch.

        Parameters
        ----------
        position : (n, 3) m
        rotation : (n, 3, 3) or (3, 3), tool axes as columns; each a rotation matrix
            (orthonormal to :data:`ROTATION_TOLERANCE`, det +1)
        branch : (3,) of +-1
            ``(shoulder, elbow, wrist)`` as returned by :meth:`branch`.
        q_ref : (6,) or (n, 6) rad, optional
            Reference configuration: each joint is shifted by multiples of 2 pi to lie nearest
            to it, and at the wrist singularity (``sin q5 = 0``) joint 4 keeps its value.
        name : str
            What the poses are called in reach and range errors.

        Raises
        ------
        ShapeError, NonFiniteError, ValueError
            A malformed argument, naming it and the first bad sample (from 0).
        LimitError
            A pose out of reach, or outside the joint ranges, naming the sample (and joint).
        """
        self._check_inverse_layout()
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
        if q_ref is not None:
            if np.ndim(q_ref) == 1:
                q_ref = np.broadcast_to(as_vector("q_ref", q_ref, size=6), (n, 6))
            else:
                q_ref = as_signal("q_ref", q_ref, n_joints=6)
                if q_ref.shape[0] != n:
                    raise ShapeError(f"q_ref: expected shape (6,) or ({n}, 6) like position, got {q_ref.shape}")
        q = np.empty((n, 6))
        for lo in range(0, n, _CHUNK):
            hi = min(lo + _CHUNK, n)
            ref = None if q_ref is None else q_ref[lo:hi]
            q[lo:hi] = self._inverse_chunk(p[lo:hi], R[lo:hi], signs, ref, lo, name)
        self.check_range(q, name=name)
        return q

    def _inverse_chunk(self, p, R, signs, q_ref, offset: int, name: str) -> np.ndarray:
        """:meth:`inverse` of validated poses ``p`` (b, 3), ``R`` (b, 3, 3), samples ``offset`` on."""
        s_sh, s_el, s_wr = signs
        b = p.shape[0]
        d1, a1, a2, a3, d4, d6 = self.d[0], self.a[0], self.a[1], self.a[2], self.d[3], self.d[5]
        o = self.theta_offset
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
            raise LimitError(f"{name}: sample {k + offset} at {np.round(p[k], 4).tolist()} m is out of the arm's reach")
        psi = s_el * np.arccos(np.clip(cos_psi, -1.0, 1.0))
        # direction angles are measured from the shoulder's 'up' towards 'forward'
        q2_dir = np.arctan2(rho, eta) - np.arctan2(L * np.sin(psi), a2 + L * np.cos(psi))
        q[:, 1] = q2_dir - (o[1] + np.pi / 2)
        q[:, 2] = psi + delta - (o[2] + np.pi / 2)

        R03 = self._frames(q, 3, 3)[:, 0, :3, :3]  # q4..q6 still zero
        # R36 = R03^T R06 = Rz(q4) Ry(-q5) Rz(q6) for this wrist layout
        R36 = np.einsum("nji,njk->nik", R03, R)  # the tool is not rotated against the flange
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
