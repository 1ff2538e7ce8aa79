"""Compiled kernels of the simulated robot: rigid-body dynamics, drive trains, servo cascade.

Everything numba compiles lives in this one module on purpose: numba's on-disk cache
(``cache=True``) is invalidated only when the file defining a function changes, not when a
function it calls from another file does, so a split would let a stale cache run old code.
Every kernel uses ``error_model="numpy"``: a division by zero gives inf or nan instead of
raising, which spares the zero checks in the inner loop (the wrapper validates the values).
Each kernel is called with one set of argument types (C-contiguous, writable float64 arrays,
``Contact`` fields of fixed types whether active or not), so it compiles once.

Rigid-body dynamics
-------------------
All quantities are in the world frame (base at the origin, z up), SI units. The chain is
described by a :class:`Chain` of arrays: joint ``i`` sits at ``offsets[i]`` in the frame of joint
``i - 1`` (the world for joint 0) and turns about ``axes[i]`` of that frame; at ``q = 0`` every joint
frame is parallel to the world. Body ``i`` moves with joint ``i``. The mass matrix comes from the
composite-rigid-body algorithm, the bias forces (Coriolis, centrifugal and gravity,
``C(q, qd) qd + g(q)``) from recursive Newton-Euler; both share one kinematics pass. Functions
ending in ``_into`` write into preallocated arrays (the simulator's inner loop calls them a
thousand times per simulated second); the others allocate their result.

Drive trains, servo cascade, command interface
----------------------------------------------
One call of :func:`simulate` runs a whole trajectory: per command cycle it samples the encoders
and the true link angles (:func:`sample_into`) and the wrist sensor (:func:`sensor_wrench_into`),
then runs ``servo.substeps`` servo periods of ``servo.h`` seconds, each made of named kernels:
the command interface (:func:`reference_into`, from where :func:`reference_rows_into` places the
cycle in the commands), the per-axis cascade on the motor side (:func:`servo_into`: P position
loop, PI speed loop with anti-windup and the current limit (:func:`speed_loop`), the current loop
discretised exactly (:func:`current_loop`)), the gears
(:func:`gear_torques_into`, :func:`drive_torques_into`), the link dynamics, the rigid axes'
joint friction (:func:`rigid_friction_into`) and the motors (:func:`motors_step`).

Axis layout: the first ``n_elastic`` axes have an elastic gear (motor and link are separate
bodies joined by a spring-damper on the motor side, friction on the motor); the remaining axes
are rigid (motor inertia reflected to the joint as armature, friction on the joint side).
Mechanics are integrated with semi-implicit (symplectic) Euler; Coulomb friction with stiction
is an implicit velocity projection: an axis sticks when friction can stop it within one servo
period, which neither chatters nor needs smoothing.

Contact with a contour and the wrist sensor
-------------------------------------------
With an active :class:`Contact` the tool centre point (TCP) touches a vertical cylindrical
contour of radius ``r(theta) = R + sum_m (A_m cos m theta + B_m sin m theta)`` about a vertical
axis. The contact is unilateral: with penetration ``g(p) = side * (r(theta) - rho)`` of the
rigid TCP ``p`` (``rho``, ``theta``: its horizontal distance and angle about the axis) the tool
feels ``F = -k g grad g`` while ``g > 0`` (the force of the potential ``k g² / 2``, ``k`` the
sensor's stiffness normal to the contour) plus Coulomb friction ``mu |F|`` against the TCP's
sliding velocity, regularised below ``slip_speed``. Every servo period the contact acts back on
the links as ``tau = J(q)^T (F, 0)``: the geometric Jacobian of the TCP at the true link angles,
the torque about the TCP of a point contact being zero. At each command instant the kernel
records what the wrist sensor at the flange reads (see :func:`simulate`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit


class Chain(NamedTuple):
    """Arrays describing an ``n``-joint serial chain (world frame, SI units).

    offsets : (n, 3) m, position of joint i in the frame of joint i - 1
    axes : (n, 3), unit rotation axis of joint i in its own frame
    masses : (n,) kg, mass of body i
    coms : (n, 3) m, centre of mass of body i in the frame of joint i
    inertias : (n, 3, 3) kg m², inertia of body i about its centre of mass, frame of joint i
    armature : (n,) kg m², rotor inertia reflected to joint i (added to the mass matrix diagonal)
    gravity : (3,) m/s², gravitational acceleration, e.g. (0, 0, -9.81)
    """

    offsets: np.ndarray
    axes: np.ndarray
    masses: np.ndarray
    coms: np.ndarray
    inertias: np.ndarray
    armature: np.ndarray
    gravity: np.ndarray


class Workspace(NamedTuple):
    """Work arrays of one dynamics evaluation: a kinematics pass and scratch space.

    The first five are world-frame results of :func:`kinematics_into`:

    rot : (n, 3, 3), orientation of joint frame i
    origin : (n, 3) m, position of joint i
    axis : (n, 3), rotation axis of joint i
    com : (n, 3) m, centre of mass of body i
    inertia : (n, 3, 3) kg m², inertia of body i about its centre of mass
    force, torque : (n, 3) N, N m, scratch of :func:`inverse_dynamics_into`
    scratch : (4, 3), scratch vectors
    """

    rot: np.ndarray
    origin: np.ndarray
    axis: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    scratch: np.ndarray


@njit(cache=True, error_model="numpy")
def new_workspace(n):
    """Allocate the work arrays of :class:`Workspace` for an ``n``-joint chain."""
    return Workspace(
        rot=np.empty((n, 3, 3)),
        origin=np.empty((n, 3)),
        axis=np.empty((n, 3)),
        com=np.empty((n, 3)),
        inertia=np.empty((n, 3, 3)),
        force=np.empty((n, 3)),
        torque=np.empty((n, 3)),
        scratch=np.empty((4, 3)),
    )


@njit(cache=True, error_model="numpy")
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True, error_model="numpy")
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, error_model="numpy")
def kinematics_into(chain, q, kin):
    """Fill ``kin`` (:class:`Workspace`) with the world-frame pose of every joint and body.

    Parameters
    ----------
    chain : Chain
    q : (n,) rad, joint angles
    kin : Workspace, overwritten
    """
    n = q.shape[0]
    local = np.empty((3, 3))
    prev = np.eye(3)
    prev_origin = np.zeros(3)
    for i in range(n):
        # Rodrigues' formula for the joint rotation about its unit axis
        x, y, z = chain.axes[i, 0], chain.axes[i, 1], chain.axes[i, 2]
        c, s = np.cos(q[i]), np.sin(q[i])
        t = 1.0 - c
        local[0, 0], local[0, 1], local[0, 2] = t * x * x + c, t * x * y - s * z, t * x * z + s * y
        local[1, 0], local[1, 1], local[1, 2] = t * x * y + s * z, t * y * y + c, t * y * z - s * x
        local[2, 0], local[2, 1], local[2, 2] = t * x * z - s * y, t * y * z + s * x, t * z * z + c
        for r in range(3):
            kin.origin[i, r] = prev_origin[r] + (prev[r, 0] * chain.offsets[i, 0] + prev[r, 1] * chain.offsets[i, 1] + prev[r, 2] * chain.offsets[i, 2])
            kin.axis[i, r] = prev[r, 0] * x + prev[r, 1] * y + prev[r, 2] * z
            for col in range(3):
                kin.rot[i, r, col] = prev[r, 0] * local[0, col] + prev[r, 1] * local[1, col] + prev[r, 2] * local[2, col]
        R = kin.rot[i]
        for r in range(3):
            kin.com[i, r] = kin.origin[i, r] + R[r, 0] * chain.coms[i, 0] + R[r, 1] * chain.coms[i, 1] + R[r, 2] * chain.coms[i, 2]
        # inertia about the centre of mass, rotated to the world: R I R^T
        I = chain.inertias[i]
        for r in range(3):
            for col in range(3):
                local[r, col] = R[r, 0] * I[0, col] + R[r, 1] * I[1, col] + R[r, 2] * I[2, col]
        for r in range(3):
            for col in range(3):
                kin.inertia[i, r, col] = local[r, 0] * R[col, 0] + local[r, 1] * R[col, 1] + local[r, 2] * R[col, 2]
        prev = kin.rot[i]
        prev_origin = kin.origin[i]


@njit(cache=True, error_model="numpy")
def mass_matrix_into(chain, kin, M):
    """Joint-space mass matrix by the composite-rigid-body algorithm, armature included.

    Parameters
    ----------
    chain : Chain
    kin : Workspace, filled by :func:`kinematics_into` for the current ``q``
    M : (n, n) kg m², overwritten
    """
    n = kin.origin.shape[0]
    mass = 0.0
    moment = np.zeros(3)  # sum of m c over the composite body (kg m)
    inertia = np.zeros((3, 3))  # composite inertia about the world origin (kg m²)
    v0 = np.empty(3)
    lin = np.empty(3)
    ang = np.empty(3)
    tmp = np.empty(3)
    for i in range(n - 1, -1, -1):
        m = chain.masses[i]
        c = kin.com[i]
        cc = _dot(c, c)
        mass += m
        for r in range(3):
            moment[r] += m * c[r]
            for col in range(3):
                inertia[r, col] += kin.inertia[i, r, col] - m * c[r] * c[col]
            inertia[r, r] += m * cc
        # momentum of bodies i..n-1 turning at unit rate about axis i through origin i
        z = kin.axis[i]
        _cross(kin.origin[i], z, v0)  # velocity of the point at the world origin
        _cross(z, moment, lin)
        for r in range(3):
            lin[r] += mass * v0[r]
        _cross(moment, v0, ang)
        for r in range(3):
            ang[r] += inertia[r, 0] * z[0] + inertia[r, 1] * z[1] + inertia[r, 2] * z[2]
        for j in range(i + 1):
            _cross(kin.origin[j], lin, tmp)  # moment about joint j's origin = ang - o_j x lin
            value = kin.axis[j, 0] * (ang[0] - tmp[0]) + kin.axis[j, 1] * (ang[1] - tmp[1]) + kin.axis[j, 2] * (ang[2] - tmp[2])
            M[i, j] = value
            M[j, i] = value
        M[i, i] += chain.armature[i]


@njit(cache=True, error_model="numpy")
def inverse_dynamics_into(chain, kin, qd, qdd, tau):
    """Joint torques ``M(q) qdd + C(q, qd) qd + g(q)`` by recursive Newton-Euler.

    Parameters
    ----------
    chain : Chain
    kin : Workspace, filled by :func:`kinematics_into` for the current ``q``
    qd : (n,) rad/s
    qdd : (n,) rad/s²
    tau : (n,) N m, overwritten
    """
    n = qd.shape[0]
    omega = np.zeros(3)
    alpha = np.zeros(3)
    acc = np.empty(3)  # acceleration of the current joint's origin
    for r in range(3):
        acc[r] = -chain.gravity[r]
    force = kin.force
    torque = kin.torque
    d, t1, t2, wz = kin.scratch[0], kin.scratch[1], kin.scratch[2], kin.scratch[3]
    prev_origin = np.zeros(3)
    for i in range(n):
        z = kin.axis[i]
        # the origin of joint i is fixed on body i - 1
        for r in range(3):
            d[r] = kin.origin[i, r] - prev_origin[r]
        _cross(alpha, d, t1)
        _cross(omega, d, t2)
        _cross(omega, t2, d)
        for r in range(3):
            acc[r] += t1[r] + d[r]
        for r in range(3):
            wz[r] = z[r] * qd[i]
        _cross(omega, wz, t1)
        for r in range(3):
            alpha[r] += z[r] * qdd[i] + t1[r]
            omega[r] += wz[r]
        # acceleration of body i's centre of mass and the forces it needs
        for r in range(3):
            d[r] = kin.com[i, r] - kin.origin[i, r]
        _cross(alpha, d, t1)
        _cross(omega, d, t2)
        _cross(omega, t2, wz)
        m = chain.masses[i]
        for r in range(3):
            force[i, r] = m * (acc[r] + t1[r] + wz[r])
        I = kin.inertia[i]
        for r in range(3):
            t1[r] = I[r, 0] * omega[0] + I[r, 1] * omega[1] + I[r, 2] * omega[2]
        _cross(omega, t1, t2)
        for r in range(3):
            torque[i, r] = I[r, 0] * alpha[0] + I[r, 1] * alpha[1] + I[r, 2] * alpha[2] + t2[r]
        prev_origin = kin.origin[i]
    # backward pass: force and moment (about joint i's origin) that joint i transmits
    f = np.zeros(3)
    nm = np.zeros(3)
    for i in range(n - 1, -1, -1):
        if i < n - 1:
            for r in range(3):
                d[r] = kin.origin[i + 1, r] - kin.origin[i, r]
            _cross(d, f, t1)
            for r in range(3):
                nm[r] += t1[r]
        for r in range(3):
            d[r] = kin.com[i, r] - kin.origin[i, r]
        _cross(d, force[i], t1)
        for r in range(3):
            nm[r] += torque[i, r] + t1[r]
            f[r] += force[i, r]
        tau[i] = _dot(kin.axis[i], nm) + chain.armature[i] * qdd[i]


@njit(cache=True, error_model="numpy")
def cholesky_into(M, L):
    """Lower Cholesky factor ``L`` (overwritten) of the symmetric positive definite ``M``."""
    n = M.shape[0]
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        L[j, j] = np.sqrt(s)
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
            L[j, i] = 0.0


@njit(cache=True, error_model="numpy")
def cholesky_solve_into(L, b, x):
    """Solve ``L L^T x = b`` for ``x`` (overwritten; may be ``b`` itself)."""
    n = b.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]


@njit(cache=True, error_model="numpy")
def _workspace_at(chain, q):
    """A new :class:`Workspace` holding the kinematics of the chain at ``q`` (n,) rad."""
    kin = new_workspace(q.shape[0])
    kinematics_into(chain, q, kin)
    return kin


@njit(cache=True, error_model="numpy")
def mass_matrix(chain, q):
    """(n, n) kg m², joint-space mass matrix at ``q`` (n,) rad, armature included."""
    n = q.shape[0]
    kin = _workspace_at(chain, q)
    M = np.empty((n, n))
    mass_matrix_into(chain, kin, M)
    return M


@njit(cache=True, error_model="numpy")
def bias_forces(chain, q, qd):
    """(n,) N m, ``C(q, qd) qd + g(q)`` at ``q`` (n,) rad, ``qd`` (n,) rad/s: the torques of zero acceleration."""
    n = q.shape[0]
    kin = _workspace_at(chain, q)
    tau = np.empty(n)
    inverse_dynamics_into(chain, kin, qd, np.zeros(n), tau)
    return tau


@njit(cache=True, error_model="numpy")
def forward_dynamics(chain, q, qd, tau):
    """(n,) rad/s², joint accelerations under joint torques ``tau`` (n,) N m."""
    n = q.shape[0]
    kin = _workspace_at(chain, q)
    M = np.empty((n, n))
    mass_matrix_into(chain, kin, M)
    rhs = np.empty(n)
    inverse_dynamics_into(chain, kin, qd, np.zeros(n), rhs)
    for i in range(n):
        rhs[i] = tau[i] - rhs[i]
    L = np.empty((n, n))
    cholesky_into(M, L)
    cholesky_solve_into(L, rhs, rhs)
    return rhs


@njit(cache=True, error_model="numpy")
def joint_frames(chain, q):
    """World pose of every joint frame: rotations (n, 3, 3) and origins (n, 3) m at ``q`` (n,) rad."""
    kin = new_workspace(q.shape[0])
    kinematics_into(chain, q, kin)
    return kin.rot, kin.origin


class Contact(NamedTuple):
    """Arrays of a contour contact at the TCP and of the gripper beyond the wrist sensor.

    active : bool, False: no contact and no sensor (the other fields are then ignored)
    centre : (3,) m, a point on the contour's vertical axis (world frame)
    radius : float m, nominal contour radius R
    cos_coef, sin_coef : (M + 1,) m, ``A_m``, ``B_m`` of ``r(theta)`` for orders m = 0..M
    side : float, +1 when the tool presses on the outside of the contour, -1 on the inside
    stiffness : float N/m, stiffness of the sensor normal to the contour, at the contact point
    friction : float, Coulomb coefficient of the contact
    slip_speed : float m/s, speed below which friction is regularised (linear in the speed)
    tool : (3,) m, TCP in the frame of the last joint
    gripper : (3,) m, centre of mass of the gripper in the frame of the last joint
    gripper_mass : float kg, mass beyond the sensor (already part of the chain's last body)
    """

    active: bool
    centre: np.ndarray
    radius: float
    cos_coef: np.ndarray
    sin_coef: np.ndarray
    side: float
    stiffness: float
    friction: float
    slip_speed: float
    tool: np.ndarray
    gripper: np.ndarray
    gripper_mass: float


def no_contact() -> Contact:
    """An inactive :class:`Contact` (same array types as an active one: one compiled kernel)."""
    z3 = np.zeros(3)
    return Contact(False, z3, 0.0, np.zeros(1), np.zeros(1), 1.0, 0.0, 0.0, 1.0, z3.copy(), z3.copy(), 0.0)


class ContactScratch(NamedTuple):
    """Work vectors of :func:`contact_torques_into`, each (3,), world frame.

    point : m, the TCP; velocity : m/s, its velocity; force : N, the contact force on the tool;
    lever : m, from a joint's origin to the TCP; moment : N m, of the force about that origin
    """

    point: np.ndarray
    velocity: np.ndarray
    force: np.ndarray
    lever: np.ndarray
    moment: np.ndarray


@njit(cache=True, error_model="numpy")
def new_contact_scratch():
    """Allocate a :class:`ContactScratch`."""
    return ContactScratch(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))


@njit(cache=True, error_model="numpy")
def _body_point_into(kin, local, p):
    """World position ``p`` (3,) m of the point ``local`` (3,) m fixed in the last joint's frame."""
    n = kin.origin.shape[0]
    R = kin.rot[n - 1]
    for r in range(3):
        p[r] = kin.origin[n - 1, r] + R[r, 0] * local[0] + R[r, 1] * local[1] + R[r, 2] * local[2]


@njit(cache=True, error_model="numpy")
def _point_velocity_into(kin, p, qd, vp, lever, turn):
    """Velocity ``vp`` (3,) m/s of point ``p`` (3,) m of the last body: the linear Jacobian times ``qd``.

    ``lever`` and ``turn`` (3,) are work vectors (from a joint's origin to ``p``, and its axis
    crossed with that).
    """
    n = kin.origin.shape[0]
    for r in range(3):
        vp[r] = 0.0
    for i in range(n):
        for r in range(3):
            lever[r] = p[r] - kin.origin[i, r]
        _cross(kin.axis[i], lever, turn)
        for r in range(3):
            vp[r] += turn[r] * qd[i]


@njit(cache=True, error_model="numpy")
def contour_force_into(contact, p, vp, force):
    """Contact force ``force`` (3,) N on a tool point at ``p`` (3,) m moving at ``vp`` (3,) m/s.

    Returns the penetration ``g`` (m); the force is zero when ``g <= 0``.
    """
    for r in range(3):
        force[r] = 0.0
    dx = p[0] - contact.centre[0]
    dy = p[1] - contact.centre[1]
    rho = np.sqrt(dx * dx + dy * dy)
    if rho < 1e-9:
        return 0.0
    c1, s1 = dx / rho, dy / rho
    A, B = contact.cos_coef, contact.sin_coef
    radius = contact.radius + A[0]
    slope = 0.0
    cm, sm = 1.0, 0.0
    for m in range(1, A.shape[0]):
        cm, sm = cm * c1 - sm * s1, sm * c1 + cm * s1  # cos(m theta), sin(m theta)
        radius += A[m] * cm + B[m] * sm
        slope += m * (B[m] * cm - A[m] * sm)
    g = contact.side * (radius - rho)
    if g <= 0.0:
        return g
    # gradient of g: side * (r'(theta) / rho * e_theta - e_rho), horizontal
    gx = contact.side * (-slope / rho * s1 - c1)
    gy = contact.side * (slope / rho * c1 - s1)
    k = contact.stiffness
    force[0] = -k * g * gx
    force[1] = -k * g * gy
    if contact.friction > 0.0:
        norm = np.sqrt(gx * gx + gy * gy)
        nx, ny = gx / norm, gy / norm
        vn = vp[0] * nx + vp[1] * ny
        tx, ty, tz = vp[0] - vn * nx, vp[1] - vn * ny, vp[2]
        scale = contact.friction * k * g * norm / np.sqrt(tx * tx + ty * ty + tz * tz + contact.slip_speed**2)
        force[0] -= scale * tx
        force[1] -= scale * ty
        force[2] -= scale * tz
    return g


@njit(cache=True, error_model="numpy")
def contact_torques_into(contact, kin, qd, tau, work):
    """Joint torques ``tau`` (n,) N m = ``J(q)^T (F, 0)`` of the contact force at the TCP.

    ``kin`` is filled for the current ``q``; ``work`` (:class:`ContactScratch`) holds on return
    the TCP, its velocity and the contact force. Returns the penetration (m).
    """
    n = kin.origin.shape[0]
    _body_point_into(kin, contact.tool, work.point)
    _point_velocity_into(kin, work.point, qd, work.velocity, work.lever, work.moment)
    g = contour_force_into(contact, work.point, work.velocity, work.force)
    for i in range(n):
        for r in range(3):
            work.lever[r] = work.point[r] - kin.origin[i, r]
        _cross(work.lever, work.force, work.moment)
        tau[i] = _dot(kin.axis[i], work.moment)
    return g


@njit(cache=True, error_model="numpy")
def contact_torques(chain, contact, q, qd):
    """Joint torques (n,) N m of the contact at ``q`` (n,) rad, ``qd`` (n,) rad/s, and the force (3,) N."""
    n = q.shape[0]
    kin = _workspace_at(chain, q)
    tau = np.empty(n)
    work = new_contact_scratch()
    contact_torques_into(contact, kin, qd, tau, work)
    return tau, work.force.copy()


@njit(cache=True, error_model="numpy")
def tool_point(chain, contact, q):
    """(3,) m, world position of the TCP ``contact.tool`` at ``q`` (n,) rad."""
    kin = _workspace_at(chain, q)
    p = np.empty(3)
    _body_point_into(kin, contact.tool, p)
    return p


class Drives(NamedTuple):
    """Per-axis drive-train arrays, ``n`` axes of which the first ``n_elastic`` are elastic.

    ratio : (n,), gear ratio i, motor angle = i * joint angle
    motor_inertia : (n,) kg m², rotor inertia (used as a body on the elastic axes only)
    torque_constant : (n,) N m/A
    stiffness, damping : (n_elastic,) N m/rad, N m s/rad, gear spring-damper (motor side)
    rv0, rv1, peak : (n,) N m, N m s/rad, 1; Coulomb level, viscous coefficient and stiction
        factor of the friction, motor side on the elastic axes, joint side on the rigid ones
    current_limit : (n,) A, bound of the current reference
    current_step : (n, 3, 3), exact one-period update of each current loop: rows give the next
        current, the next current rate and the mean current over the period, columns are the
        coefficients of the current, its rate and the (held) current reference
    """

    ratio: np.ndarray
    motor_inertia: np.ndarray
    torque_constant: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    rv0: np.ndarray
    rv1: np.ndarray
    peak: np.ndarray
    current_limit: np.ndarray
    current_step: np.ndarray


class Servo(NamedTuple):
    """Controller and interface values.

    kp : (n,) 1/s, position gain, v_ref = kp * (reference - encoder) on the motor side
    ks : (n,) A s/rad, speed gain of the PI speed loop
    integral_time : (n,) s, integral time of the PI speed loop
    delay : (n,) int, servo periods by which the reference lags the commands: the dead time
        plus one command cycle (the fine interpolation runs one cycle behind)
    encoder_step : (n,) rad, motor angle of one encoder count
    substeps : int, servo periods per command cycle
    h : float s, servo period
    """

    kp: np.ndarray
    ks: np.ndarray
    integral_time: np.ndarray
    delay: np.ndarray
    encoder_step: np.ndarray
    substeps: int
    h: float


class SensorScratch(NamedTuple):
    """Work vectors of :func:`sensor_wrench_into`, each (3,), world frame.

    gripper : m, the gripper's centre of mass; velocity, previous_velocity : m/s, its velocity
    now and at the previous sample; load : N, its weight and inertia on the sensor;
    tcp_lever, gripper_lever : m, from the flange to the TCP and to the gripper;
    tcp_moment, gripper_moment : N m, moments of the contact force and of the load about the flange
    """

    gripper: np.ndarray
    velocity: np.ndarray
    previous_velocity: np.ndarray
    load: np.ndarray
    tcp_lever: np.ndarray
    gripper_lever: np.ndarray
    tcp_moment: np.ndarray
    gripper_moment: np.ndarray


@njit(cache=True, error_model="numpy")
def new_sensor_scratch():
    """Allocate a :class:`SensorScratch`."""
    return SensorScratch(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))


@njit(cache=True, error_model="numpy")
def _quantize(angle, count):
    """Nearest multiple of ``count`` (rad) to ``angle`` (rad)."""
    return count * np.floor(angle / count + 0.5)


@njit(cache=True, error_model="numpy")
def _friction_impulse(v_free, inv_inertia, h, rv0, peak):
    """Coulomb impulse (N m s) over one period ``h`` on an axis whose speed would be ``v_free``.

    The axis sticks (the impulse stops it) when static friction ``peak * rv0`` can stop it
    within the period; otherwise it slides against kinetic friction ``rv0``.
    """
    if abs(v_free) <= inv_inertia * h * peak * rv0:
        return -v_free / inv_inertia
    return -h * rv0 if v_free > 0 else h * rv0


# ---------------------------------------------------------------------------- command interface
@njit(cache=True, error_model="numpy")
def reference_rows_into(step, servo, row, phase):
    """Where the reference of servo period ``step`` (the first of a command cycle) falls in the commands.

    Per axis, ``step - delay`` servo periods split into whole command cycles ``row`` (n,) and the
    servo periods ``phase`` (n,) (``0 <= phase < substeps``) since the start of that cycle; the
    integer divisions of :func:`reference_into` done once per command cycle.
    """
    S = servo.substeps
    for j in range(row.shape[0]):
        late = step - servo.delay[j]
        row[j] = late // S
        phase[j] = late - row[j] * S


@njit(cache=True, error_model="numpy")
def reference_into(commands, first, start, row, phase, s, S, reference):
    """Servo reference (n,) rad, link side, ``s`` servo periods after the command cycle of ``row``, ``phase``.

    The commands (row ``k`` sent at ``k * S * h``, ``S`` servo periods per command cycle) linearly
    interpolated at ``(step - delay) * h``, ``row`` and ``phase`` as :func:`reference_rows_into`
    gives them for the cycle's first period, ``step - s``; ``start`` (n,) rad (the start pose,
    ``commands[0]`` for :func:`simulate`) before the first row. Command row ``a`` is held in
    ``commands[a - first]``: :func:`simulate` passes all the commands (``first = 0``), a stepper
    a window of the last rows. During command cycle ``k`` (``step = k * S``) the rows read are at
    most ``k`` (``delay >= S``: the fine interpolation runs one cycle behind) and at least
    ``k - ceil(delay / S)``.
    """
    for j in range(reference.shape[0]):
        a = row[j]
        r = phase[j] + s
        if r >= S:
            a += 1
            r -= S
        if a < 0:
            reference[j] = start[j]
        else:
            frac = r / S
            lo = commands[a - first, j]
            reference[j] = lo + frac * (commands[a + 1 - first, j] - lo)


# ---------------------------------------------------------------------------- servo cascade
@njit(cache=True, error_model="numpy")
def speed_loop(error, integral, ks, integral_time, limit, h):
    """PI speed loop with current limit and anti-windup, one servo period.

    Parameters
    ----------
    error : float rad/s, speed error (speed reference minus motor speed)
    integral : float rad, integral of the speed error so far
    ks : float A s/rad; integral_time : float s; limit : float A; h : float s

    Returns
    -------
    current_reference : float A, ``ks (error + integral / integral_time)`` clipped to ``+-limit``
    integral : float rad, advanced by ``h * error`` unless the reference is saturated and the
        error would drive it further into saturation (anti-windup)
    """
    i_ref = ks * (error + integral / integral_time)
    if i_ref > limit:
        i_ref = limit
        if error < 0.0:  # integrate only back out of saturation
            integral += h * error
    elif i_ref < -limit:
        i_ref = -limit
        if error > 0.0:
            integral += h * error
    else:
        integral += h * error
    return i_ref, integral


@njit(cache=True, error_model="numpy")
def current_loop(step, current, i_ref):
    """Advance one current loop by a servo period under the held reference ``i_ref`` (A).

    ``step`` (3, 3) is its row of ``Drives.current_step``; ``current`` (2,) A, A/s (current and
    rate) is updated in place. Returns the mean current (A) over the period.
    """
    c0, c1 = current[0], current[1]
    mean = step[2, 0] * c0 + step[2, 1] * c1 + step[2, 2] * i_ref
    current[0] = step[0, 0] * c0 + step[0, 1] * c1 + step[0, 2] * i_ref
    current[1] = step[1, 0] * c0 + step[1, 1] * c1 + step[1, 2] * i_ref
    return mean


@njit(cache=True, error_model="numpy")
def motor_feedback_into(drives, q, v, theta, omega, angle, speed):
    """Motor angles ``angle`` (n,) rad and speeds ``speed`` (n,) rad/s that the servo feeds back.

    The motors' own (``theta``, ``omega``, (n_elastic,)) on the elastic axes, ``i q`` and ``i v``
    (link angles and speeds (n,)) on the rigid ones.
    """
    ne = theta.shape[0]
    for j in range(angle.shape[0]):
        if j < ne:
            angle[j], speed[j] = theta[j], omega[j]
        else:
            angle[j], speed[j] = drives.ratio[j] * q[j], drives.ratio[j] * v[j]


@njit(cache=True, error_model="numpy")
def servo_into(servo, drives, reference, angle, speed, integral, current, motor_torque):
    """One servo period of every axis' cascade: P position loop, PI speed loop, current loop.

    The position loop compares the reference and the motor angle in encoder counts (motor side),
    ``v_ref = kp (quantized(i reference) - quantized(angle))`` without velocity feed-forward.

    Parameters
    ----------
    reference : (n,) rad, link side; angle, speed : (n,) rad, rad/s, motor feedback
    integral : (n,) rad, speed-loop integrals, updated
    current : (n, 2) A, A/s, current-loop states, updated
    motor_torque : (n,) N m, overwritten with the mean motor torque over the period
    """
    for j in range(reference.shape[0]):
        count = servo.encoder_step[j]
        error = servo.kp[j] * (_quantize(drives.ratio[j] * reference[j], count) - _quantize(angle[j], count)) - speed[j]
        i_ref, integral[j] = speed_loop(error, integral[j], servo.ks[j], servo.integral_time[j], drives.current_limit[j], servo.h)
        motor_torque[j] = drives.torque_constant[j] * current_loop(drives.current_step[j], current[j], i_ref)


# ---------------------------------------------------------------------------- gears and links
@njit(cache=True, error_model="numpy")
def gear_torques_into(drives, q, v, theta, omega, spring):
    """Gear spring-damper torques ``spring`` (n_elastic,) N m of the elastic axes, motor side.

    From the link angles and speeds ``q``, ``v`` (n,) rad, rad/s and the motors' ``theta``,
    ``omega`` (n_elastic,) rad, rad/s.
    """
    for j in range(spring.shape[0]):
        i = drives.ratio[j]
        spring[j] = drives.stiffness[j] * (theta[j] - i * q[j]) + drives.damping[j] * (omega[j] - i * v[j])


@njit(cache=True, error_model="numpy")
def drive_torques_into(drives, v, spring, motor_torque, bias, rhs):
    """Joint torques of the drives minus the bias forces, ``rhs`` (n,) N m (may be ``bias`` itself).

    The gear torque ``i * spring`` on the elastic axes; ``i * motor_torque`` less viscous joint
    friction ``rv1 * v`` on the rigid ones; ``bias`` (n,) N m is ``C(q, v) v + g(q)``.
    """
    ne = spring.shape[0]
    for j in range(rhs.shape[0]):
        if j < ne:
            rhs[j] = drives.ratio[j] * spring[j] - bias[j]
        else:
            rhs[j] = drives.ratio[j] * motor_torque[j] - drives.rv1[j] * v[j] - bias[j]


@njit(cache=True, error_model="numpy")
def rigid_friction_into(rv0, peak, L, v_free, W, impulse, h):
    """Add the joint-side Coulomb friction of the rigid axes to the link speeds ``v_free`` (n,) rad/s.

    Projected Gauss-Seidel on ``M^-1`` (its Cholesky factor ``L``): the impulses of all rigid
    axes stop or brake them together. ``W`` (n_rigid, n) and ``impulse`` (n_rigid,) N m s are
    overwritten with the columns of ``M^-1`` of the rigid axes and their impulses. ``rv0`` and
    ``peak`` (n,) are ``Drives.rv0`` and ``Drives.peak``: passed as arrays, not the whole
    ``Drives``, because numba increfs and decrefs every array of a NamedTuple argument on entry
    and exit of a kernel it does not inline (here about 30 atomic operations per servo period).
    """
    n = v_free.shape[0]
    nr = impulse.shape[0]
    ne = n - nr
    for r in range(nr):
        W[r, :] = 0.0
        W[r, ne + r] = 1.0
        cholesky_solve_into(L, W[r], W[r])
    for r in range(nr):
        impulse[r] = 0.0
    for _ in range(20):
        change = 0.0
        for r in range(nr):
            j = ne + r
            v = v_free[j]
            for c in range(nr):
                v += W[c, j] * impulse[c]
            v -= W[r, j] * impulse[r]
            new = _friction_impulse(v, W[r, j], h, rv0[j], peak[j])
            change = max(change, abs(new - impulse[r]))
            impulse[r] = new
        if change <= 1e-12 * h:
            break
    for r in range(nr):
        for j in range(n):
            v_free[j] += W[r, j] * impulse[r]


@njit(cache=True, error_model="numpy")
def motors_step(drives, theta, omega, motor_torque, spring, h):
    """Advance the motors of the elastic axes, ``theta``, ``omega`` (n_elastic,) rad, rad/s, by ``h`` s.

    Motor torque against the gear ``spring`` and viscous friction, then Coulomb friction with
    stiction as an implicit velocity projection (motor side).
    """
    for j in range(theta.shape[0]):
        inv_j = 1.0 / drives.motor_inertia[j]
        w_free = omega[j] + h * inv_j * (motor_torque[j] - spring[j] - drives.rv1[j] * omega[j])
        omega[j] = w_free + inv_j * _friction_impulse(w_free, inv_j, h, drives.rv0[j], drives.peak[j])
        theta[j] += h * omega[j]


# ---------------------------------------------------------------------------- what is recorded
@njit(cache=True, error_model="numpy")
def sample_into(drives, servo, q, theta, noise, measured, true):
    """Record the encoders and the links at one sample.

    ``measured`` (n,) rad: the motor encoders (``theta`` on the elastic axes, ``i q`` on the rigid
    ones) with link-side ``noise`` (n,) rad added before quantization, divided by the gear ratio;
    ``true`` (n,) rad: the link angles ``q``.
    """
    ne = theta.shape[0]
    for j in range(measured.shape[0]):
        i = drives.ratio[j]
        motor_angle = theta[j] if j < ne else i * q[j]
        counts = np.floor((motor_angle + i * noise[j]) / servo.encoder_step[j] + 0.5)
        measured[j] = counts * servo.encoder_step[j] / i
        true[j] = q[j]


@njit(cache=True, error_model="numpy")
def sensor_wrench_into(chain, contact, q, v, first, cycle, kin, tau_contact, contact_work, work, wrench):
    """What the wrist sensor reads at links ``q``, ``v`` (n,): ``wrench`` (6,) N, N m (see :func:`simulate`).

    ``first``: the first sample (at rest, no inertial load); ``cycle`` s, the time since the
    previous sample, over which the gripper's mean acceleration is taken. ``kin``,
    ``tau_contact``, ``contact_work`` are overwritten; ``work`` (SensorScratch) keeps the
    gripper's velocity for the next sample.
    """
    n = q.shape[0]
    c = contact_work
    kinematics_into(chain, q, kin)
    contact_torques_into(contact, kin, v, tau_contact, c)
    _body_point_into(kin, contact.gripper, work.gripper)
    _point_velocity_into(kin, work.gripper, v, work.velocity, work.gripper_lever, work.gripper_moment)
    for r in range(3):
        a = 0.0 if first else (work.velocity[r] - work.previous_velocity[r]) / cycle
        work.load[r] = contact.gripper_mass * (chain.gravity[r] - a)
        work.previous_velocity[r] = work.velocity[r]
    flange = kin.origin[n - 1]
    for r in range(3):
        wrench[r] = c.force[r] + work.load[r]
        work.tcp_lever[r] = c.point[r] - flange[r]
        work.gripper_lever[r] = work.gripper[r] - flange[r]
    _cross(work.tcp_lever, c.force, work.tcp_moment)
    _cross(work.gripper_lever, work.load, work.gripper_moment)
    for r in range(3):
        wrench[3 + r] = work.tcp_moment[r] + work.gripper_moment[r]


# ---------------------------------------------------------------------------- start and run
@njit(cache=True, error_model="numpy")
def _static_torques_into(chain, contact, q, kin, g, tau_contact, work):
    """Joint torques (n,) N m that hold the arm at rest at ``q`` (n,) rad: gravity minus the contact's."""
    zero = np.zeros(q.shape[0])
    kinematics_into(chain, q, kin)
    inverse_dynamics_into(chain, kin, zero, zero, g)
    if contact.active:
        contact_torques_into(contact, kin, zero, tau_contact, work)
        for j in range(q.shape[0]):
            g[j] -= tau_contact[j]


@njit(cache=True, error_model="numpy")
def equilibrium(chain, drives, servo, contact, u0):
    """Static equilibrium at command ``u0`` (n,) rad.

    The motor encoders read the quantized ``ratio * u0``; the elastic axes' links hang deflected by
    gravity and the contact force (if ``contact.active``) through the gear springs (a fixed
    point, solved to round-off).

    Returns
    -------
    q : (n,) rad, link angles
    theta : (n_elastic,) rad, motor angles of the elastic axes
    hold : (n,) A, holding currents
    """
    n = u0.shape[0]
    ne = drives.stiffness.shape[0]
    motor = np.empty(n)
    for j in range(n):
        motor[j] = _quantize(drives.ratio[j] * u0[j], servo.encoder_step[j])
    q = motor / drives.ratio
    kin = new_workspace(n)
    g = np.empty(n)
    tau_contact = np.zeros(n)
    work = new_contact_scratch()
    for _ in range(100):
        _static_torques_into(chain, contact, q, kin, g, tau_contact, work)
        change = 0.0
        for j in range(ne):
            new = (motor[j] - g[j] / (drives.ratio[j] * drives.stiffness[j])) / drives.ratio[j]
            change = max(change, abs(new - q[j]))
            q[j] = new
        if change <= 1e-15:
            break
    _static_torques_into(chain, contact, q, kin, g, tau_contact, work)
    hold = g / (drives.ratio * drives.torque_constant)
    return q, motor[:ne].copy(), hold


class State(NamedTuple):
    """What the simulated robot carries from one command cycle to the next (all updated in place).

    q, v : (n,) rad, rad/s, link angles and speeds
    theta, omega : (n_elastic,) rad, rad/s, motor angles and speeds of the elastic axes
    integral : (n,) rad, speed-loop integrals
    current : (n, 2) A, A/s, current (and its rate) of each current loop
    sensor : SensorScratch, the gripper's velocity at the previous sample (for the wrench)
    """

    q: np.ndarray
    v: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    integral: np.ndarray
    current: np.ndarray
    sensor: SensorScratch


class Work(NamedTuple):
    """Scratch arrays of one servo period (overwritten, no state). See :func:`run_cycles`."""

    reference: np.ndarray
    row: np.ndarray
    phase: np.ndarray
    motor_angle: np.ndarray
    motor_speed: np.ndarray
    motor_torque: np.ndarray
    spring: np.ndarray
    kin: Workspace
    M: np.ndarray
    L: np.ndarray
    zero: np.ndarray
    acceleration: np.ndarray
    v_new: np.ndarray
    W: np.ndarray
    impulse: np.ndarray
    tau_contact: np.ndarray
    contact: ContactScratch


@njit(cache=True, error_model="numpy")
def new_state(servo, q0, theta0, hold):
    """A :class:`State` at rest in the equilibrium ``q0, theta0, hold`` (from :func:`equilibrium`); copies them."""
    n = q0.shape[0]
    ne = theta0.shape[0]
    current = np.zeros((n, 2))  # current (A) and its rate (A/s) of each current loop
    current[:, 0] = hold
    return State(
        q=q0.copy(),
        v=np.zeros(n),
        theta=theta0.copy(),
        omega=np.zeros(ne),
        integral=servo.integral_time * hold / servo.ks,  # holding the load
        current=current,
        sensor=new_sensor_scratch(),
    )


@njit(cache=True, error_model="numpy")
def new_work(n, ne):
    """Allocate a :class:`Work` for ``n`` axes, the first ``ne`` elastic."""
    return Work(
        reference=np.empty(n),  # rad, link side
        row=np.empty(n, dtype=np.int64),  # where the reference falls in the commands (reference_rows_into)
        phase=np.empty(n, dtype=np.int64),
        motor_angle=np.empty(n),  # rad, rad/s: what the servo feeds back
        motor_speed=np.empty(n),
        motor_torque=np.empty(n),  # N m, mean over the period
        spring=np.empty(ne),  # N m, gear torques (motor side)
        kin=new_workspace(n),
        M=np.empty((n, n)),  # mass matrix and its Cholesky factor
        L=np.empty((n, n)),
        zero=np.zeros(n),
        acceleration=np.empty(n),  # N m, bias C v + g, then tau - C v - g, then solved: rad/s²
        v_new=np.empty(n),  # rad/s, link speeds at the end of the period
        W=np.empty((n - ne, n)),  # columns of M^-1 of the rigid axes
        impulse=np.zeros(n - ne),  # N m s, their friction impulses
        tau_contact=np.zeros(n),
        contact=new_contact_scratch(),
    )


@njit(cache=True, error_model="numpy")
def sample_state_into(chain, drives, servo, contact, state, work, first, noise, measured, true, wrench):
    """Record the sample at the current instant: encoders ``measured`` and links ``true`` (n,) rad
    (:func:`sample_into`, with ``noise`` (n,) rad) and, with an active contact, the wrist sensor's
    ``wrench`` (6,) (:func:`sensor_wrench_into`; ``first``: the first sample, at rest)."""
    sample_into(drives, servo, state.q, state.theta, noise, measured, true)
    if contact.active:
        sensor_wrench_into(chain, contact, state.q, state.v, first, servo.substeps * servo.h, work.kin, work.tau_contact, work.contact, state.sensor, wrench)


@njit(cache=True, error_model="numpy")
def run_cycles(chain, drives, servo, contact, commands, first, start, k0, k1, state, work, noise, measured, true, wrench):
    """Advance ``state`` (:class:`State`) through command cycles ``k0 .. k1 - 1``, each from ``t_k``
    to ``t_{k+1}`` followed by the sample at ``t_{k+1}`` into row ``k - k0`` of ``measured``,
    ``true`` (n,) rad and ``wrench`` (6,) (noise from row ``k - k0`` of ``noise``).

    ``servo.substeps`` servo periods of ``servo.h`` s per cycle. Command row ``a`` is
    ``commands[a - first]``; the rows read are ``k - ceil(delay / substeps)`` to ``k``
    (:func:`reference_into`), ``start`` (n,) rad before row 0. ``work`` (:class:`Work`) is scratch.
    The one implementation of the command cycles: :func:`simulate` runs them all in one call, a
    stepper one per call (:func:`step`). (One call for many cycles, not one per cycle: numba
    counts references of every array of the arguments at each call.)
    """
    q, v, theta, omega = state.q, state.v, state.theta, state.omega
    integral, current, sensor = state.integral, state.current, state.sensor
    n = q.shape[0]
    h = servo.h
    reference, row, phase = work.reference, work.row, work.phase
    motor_angle, motor_speed, motor_torque, spring = work.motor_angle, work.motor_speed, work.motor_torque, work.spring
    kin, M, L, zero, acceleration, v_new = work.kin, work.M, work.L, work.zero, work.acceleration, work.v_new
    W, impulse, tau_contact, contact_work = work.W, work.impulse, work.tau_contact, work.contact
    for k in range(k0, k1):
        reference_rows_into(k * servo.substeps, servo, row, phase)
        for s in range(servo.substeps):
            # the servo acts on the state at the period's start; then links and motors follow by
            # semi-implicit (symplectic) Euler, friction as implicit velocity projections
            reference_into(commands, first, start, row, phase, s, servo.substeps, reference)
            motor_feedback_into(drives, q, v, theta, omega, motor_angle, motor_speed)
            servo_into(servo, drives, reference, motor_angle, motor_speed, integral, current, motor_torque)
            gear_torques_into(drives, q, v, theta, omega, spring)
            kinematics_into(chain, q, kin)
            mass_matrix_into(chain, kin, M)
            inverse_dynamics_into(chain, kin, v, zero, acceleration)
            drive_torques_into(drives, v, spring, motor_torque, acceleration, acceleration)
            if contact.active:
                contact_torques_into(contact, kin, v, tau_contact, contact_work)
                for j in range(n):
                    acceleration[j] += tau_contact[j]
            cholesky_into(M, L)
            cholesky_solve_into(L, acceleration, acceleration)
            for j in range(n):
                v_new[j] = v[j] + h * acceleration[j]
            rigid_friction_into(drives.rv0, drives.peak, L, v_new, W, impulse, h)
            motors_step(drives, theta, omega, motor_torque, spring, h)
            for j in range(n):
                v[j] = v_new[j]
                q[j] += h * v[j]
        # the sample at t_{k+1} (sample_state_into, unpacked: fewer arrays per call)
        sample_into(drives, servo, q, theta, noise[k - k0], measured[k - k0], true[k - k0])
        if contact.active:
            sensor_wrench_into(chain, contact, q, v, False, servo.substeps * h, kin, tau_contact, contact_work, sensor, wrench[k - k0])


@njit(cache=True, error_model="numpy")
def step(chain, drives, servo, contact, window, first, start, k, state, work, noise, measured, true, wrench):
    """One command cycle of a stepper: :func:`run_cycles` for cycle ``k`` and its sample at ``t_{k+1}``.

    ``window`` holds command rows ``first ..`` (at least down to ``k - ceil(delay / substeps)``
    and up to ``k``); ``noise`` (n,) rad is the measurement noise of sample ``k + 1``;
    ``measured``, ``true`` (n,), ``wrench`` (6,) are overwritten with it.
    """
    n = measured.shape[0]
    run_cycles(
        chain,
        drives,
        servo,
        contact,
        window,
        first,
        start,
        k,
        k + 1,
        state,
        work,
        noise.reshape(1, n),
        measured.reshape(1, n),
        true.reshape(1, n),
        wrench.reshape(1, 6),
    )


@njit(cache=True, error_model="numpy")
def simulate(chain, drives, servo, contact, commands, noise, q0, theta0, hold):
    """Execute joint position commands from rest in the equilibrium ``q0, theta0, hold``.

    Parameters
    ----------
    chain : Chain, the links (armature of the rigid axes included)
    drives : Drives
    servo : Servo
    contact : Contact, the contour and the sensor's gripper; inactive: free motion
    commands : (N, n) rad, row k sent at ``t_k = k * substeps * h``; the servo reference is their
        linear interpolation ``servo.delay`` servo periods late (:func:`reference_into`)
    noise : (N, n) rad, link-side measurement noise added before quantization of sample k
    q0, theta0, hold : the start, as returned by :func:`equilibrium` for ``commands[0]``

    Returns
    -------
    measured : (N, n) rad, encoder counts times the link-side resolution, sampled at ``t_k``
    true : (N, n) rad, link angles at ``t_k``
    wrench : (N, 6) N, N m, zero without contact. With contact, what the wrist sensor reads at
        ``t_k``: force and torque (about the origin of the last joint frame, the flange) that
        the tool exerts on the flange, world axes. The contact force at ``t_k`` plus the
        gripper's weight and inertia, ``m (gravity - a)`` at its centre of mass, with ``a`` the
        gripper's mean acceleration over the command cycle ending at ``t_k`` (0 at ``t_0``, at
        rest): the measuring element averages the inertial load over a cycle, which hides the
        current loops' ripple of single servo periods.

    The sample at ``t_0``, then every command cycle and its sample in one :func:`run_cycles`
    call; a stepper runs the same kernel one cycle per call (:func:`step`).
    """
    N, n = commands.shape
    ne = drives.stiffness.shape[0]
    state = new_state(servo, q0, theta0, hold)  # at rest in the equilibrium
    work = new_work(n, ne)
    start = commands[0]
    measured = np.empty((N, n))
    true = np.empty((N, n))
    wrench = np.zeros((N, 6))
    at_rest = N > 0  # a runtime bool (a literal True would compile a second signature)
    sample_state_into(chain, drives, servo, contact, state, work, at_rest, noise[0], measured[0], true[0], wrench[0])
    run_cycles(chain, drives, servo, contact, commands, 0, start, 0, N - 1, state, work, noise[1:], measured[1:], true[1:], wrench[1:])
    return measured, true, wrench
