"""Forward, differential and inverse kinematics of a six-axis arm with a spherical wrist.

The arm is described by a classical Denavit-Hartenberg table. World frame at the robot's base,
z up, x forward (ROS REP 103), metres and radians. Every function is vectorised over samples:
joint angles come as ``(n_samples, 6)`` (a single ``(6,)`` configuration is also accepted and
gives unbatched results).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import as_signal, as_vector, readonly
from ..errors import LimitError, ShapeError

#: |sin q5| below which the wrist counts as singular and joint 4 keeps its reference value.
_WRIST_SINGULAR = 1e-6
#: alpha column of the arm layout the analytic inverse supports (PUMA / Manutec / KUKA style).
_SPHERICAL_WRIST_ALPHA = np.radians([-90.0, 0.0, -90.0, 90.0, -90.0, 0.0])


def _batch_q(q) -> tuple[np.ndarray, bool]:
    arr = np.asarray(q, dtype=np.float64)
    if arr.ndim == 1:
        return as_signal("q", arr[None, :], n_joints=6), True
    return as_signal("q", arr, n_joints=6), False


def _dh_transforms(theta: np.ndarray, d: np.ndarray, a: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """(n, 4, 4) homogeneous transforms Rz(theta) Tz(d) Tx(a) Rx(alpha) for (n,) angles."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    out = np.zeros(theta.shape + (4, 4))
    out[..., 0, 0], out[..., 0, 1], out[..., 0, 2], out[..., 0, 3] = ct, -st * ca, st * sa, a * ct
    out[..., 1, 0], out[..., 1, 1], out[..., 1, 2], out[..., 1, 3] = st, ct * ca, -ct * sa, a * st
    out[..., 2, 1], out[..., 2, 2], out[..., 2, 3] = sa, ca, d
    out[..., 3, 3] = 1.0
    return out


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
    tool_offset: np.ndarray = (0.0, 0.0, 0.0)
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
    def frames(self, q) -> np.ndarray:
        """Joint frames: ``(n, 8, 4, 4)``: base, DH frames 1..6, TCP (or ``(8, 4, 4)`` for a (6,) q)."""
        qb, single = _batch_q(q)
        n = qb.shape[0]
        out = np.empty((n, 8, 4, 4))
        out[:, 0] = np.eye(4)
        A = _dh_transforms(qb + self.theta_offset, self.d, self.a, self.alpha)  # (n, 6, 4, 4)
        for i in range(6):
            out[:, i + 1] = out[:, i] @ A[:, i]
        tool = np.eye(4)
        tool[:3, 3] = self.tool_offset
        out[:, 7] = out[:, 6] @ tool
        return out[0] if single else out

    def forward(self, q) -> tuple[np.ndarray, np.ndarray]:
        """TCP pose: position ``(n, 3)`` m and rotation ``(n, 3, 3)`` (tool axes as columns)."""
        T = self.frames(q)[..., 7, :, :]
        return T[..., :3, 3].copy(), T[..., :3, :3].copy()

    def position(self, q) -> np.ndarray:
        """TCP position, ``(n, 3)`` m."""
        return self.forward(q)[0]

    def wrist_centre(self, q) -> np.ndarray:
        """Intersection of the wrist axes, ``(n, 3)`` m."""
        return self.frames(q)[..., 4, :3, 3].copy()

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
        rotation : (n, 3, 3) or (3, 3), tool axes as columns
        branch : (3,) of +-1
            ``(shoulder, elbow, wrist)`` as returned by :meth:`branch`.
        q_ref : (6,) or (n, 6) rad, optional
            Reference configuration: each joint is shifted by multiples of 2 pi to lie nearest
            to it, and at the wrist singularity (``sin q5 = 0``) joint 4 keeps its value.
        name : str
            What the poses are called in error messages.

        Raises
        ------
        LimitError
            A pose out of reach, or outside the joint ranges, naming the sample (and joint).
        """
        self._check_inverse_layout()
        p = np.array(position, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            raise ShapeError(f"position: expected shape (n_samples, 3), got {p.shape}")
        n = p.shape[0]
        R = np.array(rotation, dtype=np.float64)
        if R.shape == (3, 3):
            R = np.broadcast_to(R, (n, 3, 3))
        if R.shape != (n, 3, 3):
            raise ShapeError(f"rotation: expected shape ({n}, 3, 3) or (3, 3), got {R.shape}")
        if not (np.isfinite(p).all() and np.isfinite(R).all()):
            k = int(np.argmax(~np.isfinite(p).all(axis=1) | ~np.isfinite(R).all(axis=(1, 2))))
            raise ValueError(f"position/rotation: sample {k} is not finite")
        s_sh, s_el, s_wr = (float(b) for b in as_vector("branch", branch, size=3))
        if q_ref is not None:
            q_ref = np.broadcast_to(as_vector("q_ref", q_ref, size=6) if np.ndim(q_ref) == 1 else as_signal("q_ref", q_ref, n_joints=6), (n, 6))

        d1, a1, a2, a3, d4, d6 = self.d[0], self.a[0], self.a[1], self.a[2], self.d[3], self.d[5]
        o = self.theta_offset
        # wrist centre: TCP minus the flange-to-TCP offset and d6 along the tool z axis
        flange_to_tcp = self.tool_offset + np.array([0.0, 0.0, d6])
        wc = p - np.einsum("nij,j->ni", R, flange_to_tcp)

        q = np.empty((n, 6))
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
            raise LimitError(f"{name}: sample {k} at {np.round(p[k], 4).tolist()} m is out of the arm's reach")
        psi = s_el * np.arccos(np.clip(cos_psi, -1.0, 1.0))
        # direction angles are measured from the shoulder's 'up' towards 'forward'
        q2_dir = np.arctan2(rho, eta) - np.arctan2(L * np.sin(psi), a2 + L * np.cos(psi))
        q[:, 1] = q2_dir - (o[1] + np.pi / 2)
        q[:, 2] = psi + delta - (o[2] + np.pi / 2)

        T3 = self.frames(np.column_stack([q[:, :3], np.zeros((n, 3))]))[:, 3]
        # R36 = R03^T R06 = Rz(q4) Ry(-q5) Rz(q6) for this wrist layout
        R36 = np.einsum("nji,njk->nik", T3[:, :3, :3], R)  # the tool is not rotated against the flange
        c5 = R36[:, 2, 2]
        # |sin q5| from the off-diagonal terms: sqrt(1 - c5²) cannot resolve it below 1e-8
        s5 = s_wr * np.hypot(R36[:, 0, 2], R36[:, 1, 2])
        q[:, 4] = np.arctan2(s5, c5)
        singular = np.abs(s5) < _WRIST_SINGULAR
        safe = np.where(singular, 1.0, s5)
        q[:, 3] = np.arctan2(-R36[:, 1, 2] / safe, -R36[:, 0, 2] / safe)
        q[:, 5] = np.arctan2(-R36[:, 2, 1] / safe, R36[:, 2, 0] / safe)
        if singular.any():
            # only q4 + q6 (c5 = 1) or q4 - q6 (c5 = -1) is defined: keep q4 from the reference
            q4 = q_ref[singular, 3] if q_ref is not None else np.zeros(int(singular.sum()))
            phi = np.arctan2(R36[singular, 1, 0], R36[singular, 0, 0])
            q[singular, 3] = q4
            q[singular, 5] = np.where(c5[singular] > 0, phi - q4, q4 - phi)
        if q_ref is not None:
            q = q_ref + np.remainder(q - q_ref + np.pi, 2 * np.pi) - np.pi
        self.check_range(q, name=name)
        return q

    def check_range(self, q: np.ndarray, *, name: str) -> None:
        """Raise ``LimitError`` naming the first sample and joint outside the joint ranges."""
        for bound, sign, word in ((self.position_min, -1.0, "below"), (self.position_max, 1.0, "above")):
            if bound is None:
                continue
            bad = sign * (q - bound) > 1e-9
            if bad.any():
                k, j = np.argwhere(bad)[0]
                raise LimitError(f"{name}: sample {k}, joint {j} needs {q[k, j]:.4f} rad, {word} its range limit {bound[j]:.4f} rad")
