"""The simulated robot in contact: the kernel's contact against the Python contact model and the
contact potential, the sensor it records, the static equilibrium, and the free-motion kernel unchanged."""

from pathlib import Path

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.sim import ManutecR3
from pathlearn.sim._kernel import bias_forces, contact_torques, equilibrium, tool_point

REFERENCE = Path(__file__).parent / "data" / "kernel_reference.npz"
HOME = ManutecR3().home
HOME_TCP = pl.kinematics.manutec_r3_kinematics().position(HOME)


def _contact(offset=(0.0, 0.119, 0.0), *, friction=0.1, gripper_mass=1.0, **sensor):
    """A disc of radius 0.125 m whose rim the home TCP presses 6 mm into (for the default offset)."""
    contour = pl.contact.Contour.irregular(HOME_TCP + np.asarray(offset), radius=0.125)
    return pl.contact.ContourContact(contour, pl.contact.CompliantSensor(gripper_mass=gripper_mass, **sensor), friction=friction)


def _move(n, amplitude, duration=1.0):
    s = np.clip(np.arange(n) * 0.008 / duration, 0.0, 1.0)
    return HOME + (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * np.asarray(amplitude)


def test_without_contact_the_kernel_is_unchanged():
    # recorded with the kernel before the contact existed (commit 1d36ae3); bit-equal on the
    # machine that recorded it, within a count where another CPU rounds differently
    ref = np.load(REFERENCE)
    robot = ManutecR3(seed=3, noise=2e-6)
    a = robot.execute(ref["commands"])
    b = robot.execute(ref["commands"][::-1].copy())
    for run, measured, true in ((a, ref["measured"], ref["true"]), (b, ref["measured_2"], ref["true_2"])):
        assert np.all(np.abs(run.measured - measured) <= robot.resolution * (1 + 1e-9))
        np.testing.assert_allclose(run.true, true, rtol=0, atol=1e-6)
    assert a.wrench is None and robot.contact is None


def test_a_contour_out_of_reach_changes_nothing_but_the_sensor_reading():
    u = _move(200, [0.2, -0.15, 0.2, 0.3, -0.3, 0.4])
    free = ManutecR3().execute(u)
    far = _contact(offset=(0.0, 3.0, 0.0))  # the disc's rim is metres away
    run = ManutecR3(contact=far).execute(u)
    np.testing.assert_array_equal(run.measured, free.measured)
    np.testing.assert_array_equal(run.true, free.true)
    # the sensor reads the gripper alone: its weight at rest, weight and inertia in motion
    np.testing.assert_allclose(run.wrench[0, :3], [0.0, 0.0, -9.81], rtol=0, atol=1e-12)
    assert np.abs(run.wrench[1:, :3] - [0.0, 0.0, -9.81]).max() > 0.1


def test_kernel_tcp_and_contact_torques_are_the_jacobian_transpose_of_the_potential_gradient(r3_kinematics, rng):
    contact = _contact(friction=0.0)
    robot = ManutecR3(contact=contact)
    chain, model = robot._chain, robot._contact
    k = contact.sensor.normal_stiffness(r3_kinematics.tool_offset)

    def potential(q):  # k g² / 2 of the TCP from pathlearn's (independent) DH kinematics
        g = contact.contour.penetration(r3_kinematics.position(q))[0]
        return 0.5 * k * max(g, 0.0) ** 2

    for _ in range(5):
        q = HOME + rng.uniform(-0.003, 0.003, 6)  # TCP within a few mm: in contact
        np.testing.assert_allclose(tool_point(chain, model, q), r3_kinematics.position(q), rtol=0, atol=1e-12)
        tau, force = contact_torques(chain, model, q, np.zeros(6))
        h = 1e-6
        grad = np.array([(potential(q + h * e) - potential(q - h * e)) / (2 * h) for e in np.eye(6)])
        np.testing.assert_allclose(tau, -grad, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(force, contact.force(r3_kinematics, q)[0], rtol=1e-12, atol=1e-12)
        assert 1.0 < np.linalg.norm(force) < 12.0
    # out of contact: no force
    tau, force = contact_torques(chain, model, HOME + [-0.02, 0.0, 0.0, 0.0, 0.0, 0.0], np.zeros(6))  # 22 mm off
    assert not force.any() and not tau.any()


def test_kernel_friction_opposes_the_sliding_with_mu_times_the_normal_force(r3_kinematics):
    contact = _contact(friction=0.3)
    robot = ManutecR3(contact=contact)
    # the TCP slides along the rim (world x, at the rim's -90 deg) at 50 mm/s and slightly up
    qd = np.linalg.solve(r3_kinematics.jacobian(HOME), [0.05, 0.0, 0.01, 0.0, 0.0, 0.0])
    _, force = contact_torques(robot._chain, robot._contact, HOME, qd)
    _, normal = contact_torques(robot._chain, robot._contact, HOME, np.zeros(6))
    v = r3_kinematics.jacobian(HOME)[:3] @ qd
    friction = force - normal
    np.testing.assert_allclose(np.linalg.norm(friction), 0.3 * np.linalg.norm(normal), rtol=1e-3)  # 1 mm/s regularisation
    assert friction @ v < -0.99 * np.linalg.norm(friction) * np.linalg.norm(v)
    np.testing.assert_allclose(force, contact.force(r3_kinematics, HOME, qd)[0], rtol=1e-12, atol=1e-12)


def test_start_in_contact_is_a_static_equilibrium_with_the_contact_force(r3_kinematics):
    contact = _contact()
    robot = ManutecR3(contact=contact)
    chain, drives, servo = robot._chain, robot._drives, robot._servo
    q0, theta0, hold = equilibrium(chain, drives, servo, robot._contact, HOME)
    tau, force = contact_torques(chain, robot._contact, q0, np.zeros(6))
    g = bias_forces(chain, q0, np.zeros(6))
    i, ne = drives.ratio, drives.stiffness.size
    np.testing.assert_allclose(i[:ne] * drives.stiffness * (theta0 - i[:ne] * q0[:ne]), (g - tau)[:ne], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(i * drives.torque_constant * hold, g - tau, rtol=1e-12, atol=1e-12)
    free = equilibrium(chain, drives, servo, ManutecR3()._contact, HOME)
    assert np.abs(q0 - free[0]).max() > 1e-7  # the contact pushes the links on their gear springs
    # held there the robot stays at rest, and the sensor reads the contact force and the gripper's weight
    run = robot.execute(np.tile(HOME, (100, 1)))
    assert np.ptp(run.true, axis=0).max() < 1e-12
    expected = pl.contact.contact_wrench(r3_kinematics, contact, run.true[:1])[0]
    expected += pl.contact.gripper_wrench(r3_kinematics, contact, run.true[:1], np.zeros((1, 3)))[0]
    np.testing.assert_allclose(run.wrench, np.tile(expected, (100, 1)), rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(run.wrench[0, :2]), 0.006 * contact.sensor.normal_stiffness(r3_kinematics.tool_offset), rtol=0.02)


def test_recorded_wrench_is_the_contact_model_on_the_true_angles(r3_kinematics):
    contact = _contact(friction=0.0, gripper_mass=0.0)
    robot = ManutecR3(contact=contact)
    path = pl.contact.tracking_path(pl.contact.ContourContact(contact.contour), 0.25)
    run = robot.execute(pl.paths.to_joints(path, r3_kinematics, q0=HOME)[:300])
    expected = pl.contact.contact_wrench(r3_kinematics, contact, run.true)
    np.testing.assert_allclose(run.wrench, expected, rtol=0, atol=1e-9)
    assert np.linalg.norm(run.wrench[:, :3], axis=1).min() > 5.0


def test_recorded_gripper_load_is_its_weight_and_mean_acceleration(r3_kinematics):
    contact = _contact(offset=(0.0, 3.0, 0.0), gripper_mass=2.0)  # no contact: the gripper alone
    run = ManutecR3(contact=contact).execute(_move(250, [0.3, -0.2, 0.3, 0.0, 0.2, 0.3], duration=1.2))
    load = run.wrench[:, :3] - [0.0, 0.0, -19.62]
    assert np.abs(load).max() > 2.0  # the motion's inertia is visible: 1 m/s² and more
    # the mean accelerations of the cycles add up to the gripper's velocity: at rest again at the
    # end, and integrated they retrace its path (276 mm) to the trapezoidal rule's error
    velocity = np.cumsum(-load / 2.0, axis=0) * run.dt
    frames = r3_kinematics.frames(run.true)[:, 6]
    p = frames[:, :3, 3] + frames[:, :3, :3] @ [0.0, 0.0, 0.125]
    retraced = p[0] + np.vstack([np.zeros(3), np.cumsum(0.5 * (velocity[1:] + velocity[:-1]), axis=0) * run.dt])
    assert np.abs(velocity[-1]).max() < 2e-4 and np.ptp(p, axis=0).max() > 0.25
    np.testing.assert_allclose(retraced, p, rtol=0, atol=5e-4)
    # and a smooth fit of the true positions explains them, up to the arm's gear vibrations
    a = pl.contact.gripper_acceleration(r3_kinematics, contact, run.true, run.dt)
    expected = pl.contact.gripper_wrench(r3_kinematics, contact, run.true, a)
    error = run.wrench[:, :3] - expected[:, :3]
    assert np.sqrt(np.mean(error**2)) < 0.05 * np.sqrt(np.mean(load**2))
    # torque of the weight and inertia about the flange: the centre of mass sits on the tool axis
    lever = r3_kinematics.frames(run.true)[:, 6, :3, 2] * 0.125
    np.testing.assert_allclose(run.wrench[:, 3:], np.cross(lever, run.wrench[:, :3]), rtol=0, atol=1e-9)


def test_sensor_noise_is_seeded_and_of_the_given_size():
    contact = _contact(force_noise=0.05, torque_noise=0.01)
    u = np.tile(HOME, (400, 1))
    a = ManutecR3(contact=contact, seed=4).execute(u)
    b = ManutecR3(contact=contact, seed=4).execute(u)
    clean = ManutecR3(contact=_contact()).execute(u)
    np.testing.assert_array_equal(a.wrench, b.wrench)
    np.testing.assert_array_equal(a.true, clean.true)  # measurement noise only
    noise = a.wrench - clean.wrench
    np.testing.assert_allclose(noise.std(axis=0), [0.05] * 3 + [0.01] * 3, rtol=0.15)


def test_contact_must_be_a_contour_contact():
    with pytest.raises(TypeError, match="contact: expected a pathlearn.contact.ContourContact, got dict"):
        ManutecR3(contact={"radius": 0.1})
