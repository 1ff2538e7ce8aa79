r"""Gravity torques of a serial arm, linear in its links' masses and first moments.

Link ``i`` (1..6, the body that joint ``i`` moves, rigidly attached to DH frame ``i``) has mass
``m_i`` and centre of mass ``c_i`` in DH frame ``i``. With the frame's origin ``p_i(q)`` and
rotation ``R_i(q)`` in the world frame and the gravitational acceleration ``g0`` (world frame,
m/s²),

.. math:: U(q) = \sum_i g_0^T \big(m_i\,p_i(q) + R_i(q)\,m_i c_i\big),\qquad
          \tau_j(q) = \partial U / \partial q_j = Y_j(q)\,\pi

is the work function of gravity (the potential energy with its sign turned) and ``tau`` the
torque gravity exerts on each joint: linear in the barycentric parameters
``pi = (m_1, m_1 c_1, ..., m_6, m_6 c_6)``, 4 per link, 24 in all (:func:`gravity_parameters`).
The torque the drives must apply to hold the arm at rest is ``-tau`` (the ``g(q)`` of
``M(q) q'' + C(q, q') q' + g(q) = tau_drive``). Joint ``j`` turns about ``z_{j-1}`` through
``o_{j-1}`` (axis and origin of DH frame ``j - 1``), which moves links ``i >= j``:

.. math:: Y_{j, i} = \big((g_0 \times z_{j-1}) \cdot (p_i - o_{j-1}),\ R_i^T (g_0 \times z_{j-1})\big),
          \qquad Y_{j, i} = 0 \ \text{for}\ i < j.

Rigidly attached loads (a tool, a payload) are part of link 6's parameters; rotor masses carried
by a link are part of that link's.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._validation import as_signal, as_vector
from ..errors import ShapeError
from .serial import Kinematics

__all__ = ["GRAVITY", "N_LINKS", "gravity_parameters", "gravity_regressor"]

#: m/s², the default gravitational acceleration: world z up (ROS REP 103).
GRAVITY = (0.0, 0.0, -9.81)
#: Links of a six-axis arm; the regressor has 4 columns per link.
N_LINKS = 6
#: Samples whose frames are computed at once (bounds the temporary frames to a few MB).
_CHUNK = 4096


@njit(cache=True)
def _row_into(T, g, j, row):
    """Row ``j`` (24,) of the regressor at the frames ``T`` (8, 4, 4) of one sample (world frame;
    0 the base, 1..6 the DH frames), gravity ``g`` (3,): zeros for the links before joint ``j``."""
    zx, zy, zz = T[j, 0, 2], T[j, 1, 2], T[j, 2, 2]
    # h = g x z: the world direction whose component of a lever gives the torque about z
    hx = g[1] * zz - g[2] * zy
    hy = g[2] * zx - g[0] * zz
    hz = g[0] * zy - g[1] * zx
    ox, oy, oz = T[j, 0, 3], T[j, 1, 3], T[j, 2, 3]
    for i in range(6):
        c = 4 * i
        if i < j:
            row[c] = 0.0
            row[c + 1] = 0.0
            row[c + 2] = 0.0
            row[c + 3] = 0.0
            continue
        F = T[i + 1]
        row[c] = hx * (F[0, 3] - ox) + hy * (F[1, 3] - oy) + hz * (F[2, 3] - oz)
        for a in range(3):  # R_i^T h
            row[c + 1 + a] = F[0, a] * hx + F[1, a] * hy + F[2, a] * hz


@njit(cache=True)
def _regressor_into(T, g, out):
    """The regressor (n, 6, 24) of frames ``T`` (n, 8, 4, 4) into ``out``."""
    for k in range(T.shape[0]):
        for j in range(6):
            _row_into(T[k], g, j, out[k, j])


@njit(cache=True)
def _static_into(T, g, theta, offset, out):
    """``out[k, j] = offset[j] + Y_j(q_k) . theta[j]`` (n, 6) for frames ``T`` (n, 8, 4, 4),
    coefficients ``theta`` (6, 24) and ``offset`` (6,); a fixed order of summation per sample,
    so that a sample's value does not depend on the samples computed with it."""
    row = np.empty(4 * 6)
    for k in range(T.shape[0]):
        for j in range(6):
            _row_into(T[k], g, j, row)
            acc = offset[j]
            for c in range(row.shape[0]):
                acc += row[c] * theta[j, c]
            out[k, j] = acc


def _batch(q) -> tuple[np.ndarray, bool]:
    arr = np.asarray(q, dtype=np.float64)
    if arr.ndim == 1:
        return as_signal("q", arr[None, :], n_joints=6), True
    return as_signal("q", arr, n_joints=6, min_samples=0), False


def _checked(kinematics, gravity) -> np.ndarray:
    if not isinstance(kinematics, Kinematics):
        raise TypeError(f"kinematics: expected a pathlearn.kinematics.Kinematics, got {type(kinematics).__name__}")
    return as_vector("gravity", gravity, size=3)


def gravity_regressor(kinematics: Kinematics, q, *, gravity=GRAVITY) -> np.ndarray:
    """The gravity regressor ``Y(q)``: the torques gravity exerts on the joints are ``Y(q) @ pi``.

    Parameters
    ----------
    kinematics : Kinematics
        The arm (its DH table and ``base``; the tool does not enter).
    q : (n, 6) rad, or (6,) for one configuration
    gravity : (3,) m/s², world frame (default (0, 0, -9.81): z up)

    Returns
    -------
    (n, 6, 24), or (6, 24) for a (6,) ``q``: row ``j`` gives joint ``j``'s torque (N m) per
    barycentric parameter of :func:`gravity_parameters`: per link ``i`` the mass (column
    ``4 i``, N m/kg) and the first moment ``m_i c_i`` in DH frame ``i + 1`` (columns ``4 i + 1``
    .. ``4 i + 3``, N m/(kg m)); the columns of links before joint ``j`` are zero. It is the
    gradient of gravity's work function ``g0 . sum_i (m_i p_i + R_i m_i c_i)``: the torque that
    holds the arm at rest is ``-Y(q) @ pi``.

    Raises
    ------
    TypeError, ShapeError, NonFiniteError
        A bad argument, naming it.
    """
    g = _checked(kinematics, gravity)
    qb, single = _batch(q)
    out = np.empty((qb.shape[0], 6, 4 * N_LINKS))
    for lo in range(0, qb.shape[0], _CHUNK):
        _regressor_into(kinematics.frames(qb[lo : lo + _CHUNK]).reshape(-1, 8, 4, 4), g, out[lo : lo + _CHUNK])
    return out[0] if single else out


def static_term(kinematics: Kinematics, q: np.ndarray, theta: np.ndarray, offset: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """``offset + Y(q_k) theta`` per joint, (n, 6), for validated ``q`` (n, 6) rad, ``theta`` (6,
    24), ``offset`` (6,), ``gravity`` (3,): each sample computed on its own, in a fixed order (the
    same value whichever samples come with it: offline and streaming filters agree exactly)."""
    out = np.empty((q.shape[0], 6))
    for lo in range(0, q.shape[0], _CHUNK):
        _static_into(kinematics.frames(q[lo : lo + _CHUNK]).reshape(-1, 8, 4, 4), gravity, theta, offset, out[lo : lo + _CHUNK])
    return out


def lever_bound(kinematics: Kinematics) -> float:
    """m, an upper bound of every lever ``|p_i - o_j|`` of the regressor's mass columns: the sum of
    the DH links' lengths ``sqrt(a_i² + d_i²)`` (0 only for an arm whose frames all coincide)."""
    return float(np.sum(np.hypot(kinematics.a, kinematics.d)))


def gravity_parameters(masses, coms) -> np.ndarray:
    """The barycentric parameters ``pi`` (24,) of :func:`gravity_regressor`: per link ``i`` its
    mass (kg) and first moment ``m_i c_i`` (kg m).

    Parameters
    ----------
    masses : (6,) kg, of links 1..6 (link 6 with everything rigidly attached to it)
    coms : (6, 3) m, centre of mass of link ``i`` in DH frame ``i``
    """
    m = as_vector("masses", masses, size=N_LINKS, item="link")
    c = np.asarray(coms, dtype=np.float64)
    if c.shape != (N_LINKS, 3):
        raise ShapeError(f"coms: expected shape ({N_LINKS}, 3), one centre of mass per link, got {c.shape}")
    c = as_vector("coms", c.ravel()).reshape(N_LINKS, 3)
    return np.column_stack([m, m[:, None] * c]).ravel()
