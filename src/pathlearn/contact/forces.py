"""Contact-tracking paths, sensor wrenches, and joint-space force signals for eq. (5).

Joint-space forces are ``J(q)^T w`` with ``J`` the geometric Jacobian of the TCP
(:meth:`pathlearn.kinematics.Kinematics.jacobian`, world frame) and ``w`` the contact force (N) on
the tool and its moment (N m) about the TCP: the joint torques the contact exerts on the robot.
The paper multiplies predicted and sensed forces by the Jacobian transpose before they enter
eq. (5); :func:`predicted_joint_forces` gives ``f_hat`` from the plan alone,
:func:`sensed_joint_forces` ``f`` from a run's sensor reading.

Wrenches are ``(n_samples, 6)``: force (N) then torque (N m) about the flange origin (the sensor
origin), world axes, like :attr:`pathlearn.Run.wrench`.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import savgol_filter

from .._validation import as_positive, carried_period, check_dt, check_period
from ..errors import ShapeError
from ..interfaces import TimeSeries
from ..kinematics import Kinematics
from ..paths import Path, circle
from .model import ContourContact, _joints

#: Default time span (s) of the Savitzky-Golay fit that estimates the gripper's acceleration: 9
#: samples at 8 ms. Shorter spans pass more encoder quantization, longer ones bend the fit.
ACCELERATION_WINDOW = 0.072


def tracking_path(
    contact: ContourContact,
    speed: float,
    *,
    start_angle: float = -np.pi / 2,
    clockwise: bool = False,
    accel: float = 2.0,
    dt: float = 0.008,
    settle: float = 0.5,
) -> Path:
    """One turn along the contour with the gripper downside (paper, Figure 6), pressed in by the preload.

    ``dt`` (s, default 0.008 as the shape functions) is the path's period; pass the robot's.

    A horizontal circle of :attr:`ContourContact.path_radius` around the contour's axis at the
    height of ``contact.contour.centre``, traversed at ``speed`` m/s (the paper: 0.031 to
    0.375) with :func:`pathlearn.paths.circle`'s rest-to-rest profile (``accel`` m/s²) and
    ``settle`` s at rest at the end. Map it to joints with :func:`pathlearn.paths.to_joints`.
    """
    if not isinstance(contact, ContourContact):
        raise TypeError(f"contact: expected a pathlearn.contact.ContourContact, got {type(contact).__name__}")
    speed = as_positive("speed", speed)
    return circle(
        center=contact.contour.centre,
        radius=contact.path_radius,
        speed=speed,
        plane="horizontal",
        start_angle=start_angle,
        clockwise=clockwise,
        orientation="downside",
        accel=accel,
        dt=dt,
        settle=settle,
        name=f"contour tracking r={contact.path_radius * 1e3:.0f} mm at {speed * 1e3:.0f} mm/s",
    )


def _check_objects(kinematics, contact) -> None:
    if not isinstance(kinematics, Kinematics):
        raise TypeError(f"kinematics: expected a pathlearn.kinematics.Kinematics, got {type(kinematics).__name__}")
    if not isinstance(contact, ContourContact):
        raise TypeError(f"contact: expected a pathlearn.contact.ContourContact, got {type(contact).__name__}")


def _flange(kinematics, q):
    """Flange origins (n, 3) m and rotations (n, 3, 3) (DH frame 6)."""
    T = kinematics.frames(q)[:, 6]
    return T[:, :3, 3], T[:, :3, :3]


def contact_wrench(kinematics, contact: ContourContact, q, qd=None) -> np.ndarray:
    """The contact's part of the sensor reading (n, 6): force (N) and torque about the flange (N m).

    For joint angles ``q`` (n, 6) rad (and speeds ``qd`` (n, 6) rad/s for friction) of a rigid
    robot; see :meth:`ContourContact.force`.
    """
    q = _joints("q", q)
    force = contact.force(kinematics, q, qd)
    origin, _ = _flange(kinematics, q)
    lever = kinematics.position(q) - origin
    return np.hstack([force, np.cross(lever, force)])


def gripper_acceleration(kinematics, contact: ContourContact, q, dt: float, *, window: float = ACCELERATION_WINDOW) -> TimeSeries:
    """Acceleration (n, 3) m/s² of the gripper's centre of mass along joint angles ``q`` (n, 6) rad.

    Row k is the mean acceleration over the sample period ending at ``k * dt`` (what the sensor's
    reading carries, see :class:`CompliantSensor`): the difference of velocities from a cubic
    Savitzky-Golay fit over ``window`` s of the gripper's positions, over ``dt``; row 0 is the
    fit's acceleration at sample 0. The encoders' quantization makes plain second differences
    useless (0.03 mm in (8 ms)² is 0.5 m/s²).
    """
    _check_objects(kinematics, contact)
    dt = check_dt("dt", dt)
    check_period("q", q, dt, owner="dt")
    q = _joints("q", q)
    origin, R = _flange(kinematics, q)
    p = origin + R @ contact.sensor.gripper_com
    n = p.shape[0]
    length = int(round(as_positive("window", window) / dt)) | 1
    length = min(length, n if n % 2 else n - 1)
    if length < 5:
        raise ShapeError(f"q: expected at least 5 samples to estimate accelerations, got {n}")
    velocity = savgol_filter(p, length, 3, deriv=1, delta=dt, axis=0, mode="interp")
    first = savgol_filter(p[:length], length, 3, deriv=2, delta=dt, axis=0, mode="interp")[:1]
    return TimeSeries(np.vstack([first, np.diff(velocity, axis=0) / dt]), dt)


def gripper_wrench(kinematics, contact: ContourContact, q, acceleration, *, gravity: float = 9.81) -> np.ndarray:
    """The gripper's part of the sensor reading (n, 6): its weight and inertia ``m (g - a)``.

    Force (N) and torque about the flange (N m) for joint angles ``q`` (n, 6) rad and the
    gripper's acceleration (n, 3) m/s² (e.g. from :func:`gripper_acceleration`).
    """
    q = _joints("q", q)
    a = np.asarray(acceleration, dtype=np.float64)
    if a.shape != (q.shape[0], 3):
        raise ShapeError(f"acceleration: expected shape ({q.shape[0]}, 3), got {a.shape}")
    origin, R = _flange(kinematics, q)
    lever = R @ contact.sensor.gripper_com
    load = contact.sensor.gripper_mass * (np.array([0.0, 0.0, -gravity]) - a)
    return np.hstack([load, np.cross(lever, load)])


def sensed_contact_wrench(run, kinematics, contact: ContourContact, *, window: float = ACCELERATION_WINDOW) -> np.ndarray:
    """The contact wrench (n, 6) in a run: ``run.wrench`` minus the gripper's weight and inertia.

    The gripper's acceleration is estimated from the measured joint angles
    (:func:`gripper_acceleration`): "compensated separately, using the approximately known
    trajectory" (paper, section 4.2). Force (N), torque about the flange (N m), world axes.
    """
    if run.wrench is None:
        raise ValueError("run: expected a run with a force/torque sensor reading (run.wrench), got wrench=None")
    a = gripper_acceleration(kinematics, contact, run.measured, run.dt, window=window)
    return run.wrench - gripper_wrench(kinematics, contact, run.measured, a)


def _joint_space(kinematics, q, wrench) -> np.ndarray:
    """``J(q)^T (f, tau_tcp)`` (n, 6) N m for wrenches (n, 6) with torque about the flange."""
    origin, _ = _flange(kinematics, q)
    lever = kinematics.position(q) - origin
    torque_tcp = wrench[:, 3:] - np.cross(lever, wrench[:, :3])
    J = kinematics.jacobian(q)
    return np.einsum("nij,ni->nj", J, np.hstack([wrench[:, :3], torque_tcp]))


def predicted_joint_forces(q_des, kinematics, contact: ContourContact, *, dt: float | None = None) -> TimeSeries:
    """Predicted contact forces in joint space, ``f_hat`` of eq. (5), (N, 6) N m.

    From the plan alone, no simulation: the rigid robot on the desired joint path ``q_des``
    (N, 6) rad pressing against ``contact``'s contour (pass ``contact.nominal()`` for the
    contour known in advance, without its irregularities), friction along the planned motion
    (speeds from central differences over ``dt`` s). Row k is ``J(q_des[k])^T (F_k, 0)``.
    ``dt`` defaults to the period ``q_des`` carries (:func:`pathlearn.paths.to_joints`); a bare
    array needs it. Returns a :class:`~pathlearn.TimeSeries` at ``dt``.
    """
    _check_objects(kinematics, contact)
    if dt is None:
        dt = carried_period(q_des)
        if dt is None:
            raise ValueError("dt: expected the period (s) of q_des, got None (q_des is a bare array carrying no period)")
    dt = check_dt("dt", dt)
    check_period("q_des", q_des, dt, owner="dt")
    q = _joints("q_des", q_des)
    qd = np.gradient(q, dt, axis=0) if q.shape[0] > 1 else np.zeros_like(q)
    return TimeSeries(_joint_space(kinematics, q, contact_wrench(kinematics, contact, q, qd)), dt)


def sensed_joint_forces(run, kinematics, contact: ContourContact, *, window: float = ACCELERATION_WINDOW) -> np.ndarray:
    """Sensed contact forces in joint space, ``f`` of eq. (5), (N, 6) N m.

    :func:`sensed_contact_wrench` of ``run`` (the gripper's weight and inertia removed) mapped by
    ``J^T`` at the measured joint angles.
    """
    _check_objects(kinematics, contact)
    return TimeSeries(_joint_space(kinematics, run.measured, sensed_contact_wrench(run, kinematics, contact, window=window)), run.dt)
