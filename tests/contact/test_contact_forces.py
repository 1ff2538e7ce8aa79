"""Tracking paths and the joint-space force signals of eq. (5): Jacobian transpose against the
contact potential, predicted against sensed, and errors."""

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.contact import CompliantSensor, Contour, ContourContact

HOME = pl.sim.ManutecR3().home


@pytest.fixture(scope="module")
def contact(r3_kinematics):
    return ContourContact(Contour.irregular(r3_kinematics.position(HOME)))


def test_tracking_path_is_the_preloaded_circle_gripper_downside(contact, r3_kinematics):
    path = pl.contact.tracking_path(contact, 0.125)
    rho = contact.contour.radial_distance(path.position)
    np.testing.assert_allclose(rho, 0.119, rtol=0, atol=1e-12)
    np.testing.assert_allclose(path.position[:, 2], contact.contour.centre[2], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(path.rotation[0], pl.paths.ORIENTATIONS["downside"])
    assert path.speed.max() == pytest.approx(0.125, rel=1e-3)
    assert path.length == pytest.approx(2 * np.pi * 0.119, rel=1e-4)
    g = contact.contour.penetration(path.position)
    assert 0.0058 < g.min() and g.max() < 0.0062  # the 6 mm preload, give or take the irregularities
    q = pl.paths.to_joints(path, r3_kinematics, q0=HOME)
    np.testing.assert_allclose(r3_kinematics.position(q), path.position, rtol=0, atol=1e-9)


def test_predicted_joint_forces_are_minus_the_gradient_of_the_contact_potential(contact, r3_kinematics):
    frictionless = contact.replace(friction=0.0)
    q = pl.paths.to_joints(pl.contact.tracking_path(frictionless, 0.25), r3_kinematics, q0=HOME)[::40]
    assert q.dt is None  # every 40th sample: no longer at the path's period
    f_hat = pl.contact.predicted_joint_forces(q, r3_kinematics, frictionless, dt=40 * 0.008)
    k = contact.sensor.normal_stiffness(r3_kinematics.tool_offset)

    def potential(qi):
        g = contact.contour.penetration(r3_kinematics.position(qi))[0]
        return 0.5 * k * max(g, 0.0) ** 2

    h = 1e-6
    for qi, fi in zip(q, f_hat):
        grad = np.array([(potential(qi + h * e) - potential(qi - h * e)) / (2 * h) for e in np.eye(6)])
        np.testing.assert_allclose(fi, -grad, rtol=1e-6, atol=1e-7)
    assert np.abs(f_hat).max() > 1.0  # N m: the 6.7 N preload at about a metre


def test_predicted_friction_takes_mu_times_the_normal_force_times_the_speed_of_power(contact, r3_kinematics):
    contact = contact.nominal()  # on a round contour the normal force does no work
    path = pl.contact.tracking_path(contact, 0.25)
    q = pl.paths.to_joints(path, r3_kinematics, q0=HOME)
    f_hat = pl.contact.predicted_joint_forces(q, r3_kinematics, contact)
    qd = np.gradient(q, 0.008, axis=0)
    power = np.einsum("nj,nj->n", f_hat, qd)  # W: F . v of the contact on the moving TCP
    speed = np.linalg.norm(np.gradient(path.position, 0.008, axis=0), axis=1)
    normal = np.linalg.norm(contact.force(r3_kinematics, q), axis=1)
    steady = speed > 0.2
    np.testing.assert_allclose(power[steady], -0.1 * normal[steady] * speed[steady], rtol=5e-3)


def test_sensed_joint_forces_map_the_sensor_reading_by_the_jacobian_transpose(contact, r3_kinematics):
    bare = contact.replace(friction=0.0, sensor=CompliantSensor(gripper_mass=0.0))
    robot = pl.sim.ManutecR3(contact=bare)
    q_des = pl.paths.to_joints(pl.contact.tracking_path(bare, 0.125), robot.kinematics, q0=HOME)
    run = robot.execute(q_des)
    f = pl.contact.sensed_joint_forces(run, r3_kinematics, bare)
    # the sensor reads the contact force at the true TCP; J^T is taken at the measured angles, and
    # so is the lever that moves the torque from the flange to the TCP: the gear deflection
    # (about 1 mrad) leaves a few mN m
    J = r3_kinematics.jacobian(run.measured)
    force = bare.force(r3_kinematics, run.true)
    np.testing.assert_allclose(f, np.einsum("nij,ni->nj", J[:, :3], force), rtol=0, atol=0.01)
    # predicted from the plan, sensed from the run: alike up to the robot's path errors
    f_hat = pl.contact.predicted_joint_forces(q_des, r3_kinematics, bare.nominal())
    scale = np.abs(f_hat).max()
    assert np.abs(f - f_hat).max() < 0.2 * scale


def test_sensed_joint_forces_remove_the_gripper_load(contact, r3_kinematics):
    robot = pl.sim.ManutecR3(contact=contact)
    q_des = pl.paths.to_joints(pl.contact.tracking_path(contact, 0.375), robot.kinematics, q0=HOME)
    run = robot.execute(q_des)
    f = pl.contact.sensed_joint_forces(run, r3_kinematics, contact)
    qd = np.gradient(run.true, run.dt, axis=0)
    J = r3_kinematics.jacobian(run.measured)
    exact = np.einsum("nij,ni->nj", J[:, :3], contact.force(r3_kinematics, run.true, qd))
    raw = np.einsum("nij,ni->nj", J, np.hstack([run.wrench[:, :3], np.zeros((run.n_samples, 3))]))
    # 9.81 N of weight and about 1.2 N of centripetal inertia gone, but for the inertia of the
    # arm's gear vibrations and stick-slip, which the encoders do not see (peaks of 0.1-0.6 N m)
    assert np.abs(raw - exact).max() > 5.0
    assert np.sqrt(np.mean((f - exact) ** 2)) < 0.08 and np.abs(f - exact).max() < 1.0


def test_gripper_wrench_is_its_weight_at_rest(contact, r3_kinematics):
    q = np.tile(HOME, (20, 1))
    a = pl.contact.gripper_acceleration(r3_kinematics, contact, q, 0.008)
    np.testing.assert_allclose(a, 0.0, atol=1e-10)
    w = pl.contact.gripper_wrench(r3_kinematics, contact, q, a)
    np.testing.assert_allclose(w, np.tile([0.0, 0.0, -9.81, 0.0, 0.0, 0.0], (20, 1)), atol=1e-9)


def test_gripper_acceleration_of_a_uniform_circle_is_centripetal(contact, r3_kinematics):
    # the gripper on a horizontal circle at constant angular rate: a = -w² r towards the axis
    t = np.arange(400) * 0.008
    w, r = 2.0, 0.12
    centre = r3_kinematics.position(HOME) + [0.0, 0.0, 0.125]  # the gripper is 0.125 m above the TCP
    p = centre + r * np.column_stack([np.cos(w * t), np.sin(w * t), np.zeros_like(t)]) - [0.0, 0.0, 0.125]
    q = pl.paths.to_joints(pl.paths.sampled(p, dt=0.008), r3_kinematics, q0=HOME)
    a = pl.contact.gripper_acceleration(r3_kinematics, contact, q, 0.008)
    # the mean over the period ending at t_k: the acceleration at t_k - dt/2, to O(dt²)
    expected = -(w**2) * r * np.column_stack([np.cos(w * (t - 0.004)), np.sin(w * (t - 0.004)), np.zeros_like(t)])
    np.testing.assert_allclose(a[10:-10], expected[10:-10], rtol=0, atol=2e-4)


def test_inputs_are_left_alone(contact, r3_kinematics):
    q = pl.paths.to_joints(pl.contact.tracking_path(contact, 0.375), r3_kinematics, q0=HOME)
    before = q.copy()
    pl.contact.predicted_joint_forces(q, r3_kinematics, contact)
    pl.contact.contact_wrench(r3_kinematics, contact, q, q)
    np.testing.assert_array_equal(q, before)


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda c, k: pl.contact.predicted_joint_forces(np.zeros((5, 5)), k, c, dt=0.008), pl.ShapeError, r"q_des: expected 6 joints"),
        (lambda c, k: pl.contact.predicted_joint_forces(np.zeros((5, 6)), k, c), ValueError, r"dt: expected the period \(s\) of q_des, got None"),
        (
            lambda c, k: pl.contact.predicted_joint_forces(pl.TimeSeries(np.zeros((5, 6)), 0.004), k, c, dt=0.008),
            pl.PeriodError,
            r"q_des: sampled every 0.004 s, but dt is 0.008 s",
        ),
        (
            lambda c, k: pl.contact.predicted_joint_forces(np.zeros((5, 6)), c, k, dt=0.008),
            TypeError,
            r"kinematics: expected a pathlearn.kinematics.Kinematics, got ContourContact",
        ),
        (
            lambda c, k: pl.contact.sensed_joint_forces(pl.Run(dt=0.008, command=np.zeros((5, 6)), measured=np.zeros((5, 6))), k, c),
            ValueError,
            r"run: expected a run with a force/torque sensor reading",
        ),
        (
            lambda c, k: pl.contact.gripper_wrench(k, c, np.zeros((4, 6)), np.zeros((3, 3))),
            pl.ShapeError,
            r"acceleration: expected shape \(4, 3\), got \(3, 3\)",
        ),
        (lambda c, k: pl.contact.gripper_acceleration(k, c, np.zeros((4, 6)), 0.008), pl.ShapeError, r"q: expected at least 5 samples"),
        (lambda c, k: pl.contact.tracking_path(c, -0.1), ValueError, r"speed: expected a finite number > 0"),
        (lambda c, k: pl.contact.tracking_path(c.contour, 0.1), TypeError, r"contact: expected a pathlearn.contact.ContourContact, got Contour"),
        (lambda c, k: c.force(k, np.zeros((3, 6)), np.zeros((2, 6))), pl.ShapeError, r"qd: expected shape \(3, 6\) like q"),
    ],
)
def test_bad_inputs_raise_clear_errors(contact, r3_kinematics, call, error, match):
    with pytest.raises(error, match=match):
        call(contact, r3_kinematics)
