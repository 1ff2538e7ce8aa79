"""Rigid-body dynamics of the simulated Manutec r3 against MuJoCo, energy, and the kinematic chain."""

import mujoco
import numpy as np
import pytest

import pathlearn as pl
from pathlearn.sim import ManutecR3, ManutecR3Parameters
from pathlearn.sim._kernel import bias_forces, forward_dynamics, joint_frames, mass_matrix, tool_point
from pathlearn.sim.manutec_r3 import numeric_model

P = ManutecR3Parameters()
CHAIN = numeric_model(P)[0]


def _vec(x):
    return " ".join(f"{float(v):.17g}" for v in np.ravel(x))


def _full_inertia(I):
    return _vec([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])


def mujoco_model(p: ManutecR3Parameters) -> mujoco.MjModel:
    """An MJCF model built from the same parameters: six hinges, the payload as a welded child body.

    The payload is given in the DH flange frame; ``flange_rotation`` turns it into joint 6's frame.
    """
    R = p.flange_rotation
    armature = p.motor_inertia * p.gear_ratio**2
    armature[: p.n_elastic] = 0.0
    inertias = np.array(p.link_inertias)
    # Body 1 only ever turns about the fixed z axis through its centre of mass, so its Ixx and
    # Iyy (0.001, which violate MuJoCo's triangle inequality next to Izz = 1.16) cannot act;
    # any admissible value gives the same dynamics.
    inertias[0, 0, 0] = inertias[0, 1, 1] = inertias[0, 2, 2]
    xml = ""
    for i in range(6):
        xml += (
            f'<body name="link{i + 1}" pos="{_vec(p.joint_offsets[i])}">'
            f'<joint name="q{i + 1}" type="hinge" axis="{_vec(p.joint_axes[i])}" armature="{armature[i]:.17g}"/>'
            f'<inertial pos="{_vec(p.link_coms[i])}" mass="{p.link_masses[i]:.17g}" fullinertia="{_full_inertia(inertias[i])}"/>'
        )
    xml += (
        f'<body name="payload"><inertial pos="{_vec(R @ p.payload_com)}" mass="{p.payload_mass:.17g}" '
        f'fullinertia="{_full_inertia(R @ p.payload_inertia @ R.T)}"/></body>'
    )
    xml += "</body>" * 6
    mjcf = (
        '<mujoco><compiler angle="radian" inertiafromgeom="false"/>'
        f'<option gravity="0 0 {-p.gravity:.17g}" integrator="RK4"/>'
        f"<worldbody>{xml}</worldbody></mujoco>"
    )
    model = mujoco.MjModel.from_xml_string(mjcf)
    for flag in ("CONSTRAINT", "CONTACT", "LIMIT", "FRICTIONLOSS", "SPRING", "DAMPER", "ACTUATION"):
        model.opt.disableflags |= getattr(mujoco.mjtDisableBit, f"mjDSBL_{flag}")
    model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    return model


@pytest.fixture(scope="module")
def mj():
    model = mujoco_model(P)
    return model, mujoco.MjData(model)


def _random_states(rng, n):
    q = rng.uniform(P.position_min, P.position_max, size=(n, 6))
    qd = rng.uniform(-2.0, 2.0, size=(n, 6))
    tau = rng.uniform(-200.0, 200.0, size=(n, 6))
    return q, qd, tau


def _mujoco_forward(mj, q, qd, tau=None):
    model, data = mj
    data.qpos[:] = q
    data.qvel[:] = qd
    data.qfrc_applied[:] = 0.0 if tau is None else tau
    mujoco.mj_forward(model, data)
    M = np.zeros((6, 6))
    mujoco.mj_fullM(model, data, M)
    return M, data.qfrc_bias.copy(), data.qacc.copy(), data.energy.copy()


def test_mass_matrix_bias_and_accelerations_match_mujoco(mj, rng):
    for q, qd, tau in zip(*_random_states(rng, 25)):
        M_ref, bias_ref, qacc_ref, _ = _mujoco_forward(mj, q, qd, tau)
        M = mass_matrix(CHAIN, q)
        np.testing.assert_allclose(M, M_ref, rtol=1e-9, atol=1e-9 * np.abs(M_ref).max())
        bias = bias_forces(CHAIN, q, qd)
        np.testing.assert_allclose(bias, bias_ref, rtol=1e-9, atol=1e-9 * np.abs(bias_ref).max())
        qacc = forward_dynamics(CHAIN, q, qd, tau)
        np.testing.assert_allclose(qacc, qacc_ref, rtol=1e-9, atol=1e-9 * np.abs(qacc_ref).max())


def test_mass_matrix_is_symmetric_positive_definite_and_gravity_free_bias_is_quadratic(rng):
    q, qd, _ = _random_states(rng, 1)
    M = mass_matrix(CHAIN, q[0])
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0
    # without gravity the bias C(q, qd) qd is quadratic in qd
    weightless = CHAIN._replace(gravity=np.zeros(3))
    np.testing.assert_allclose(bias_forces(weightless, q[0], 2 * qd[0]), 4 * bias_forces(weightless, q[0], qd[0]), rtol=1e-12)


def test_unforced_frictionless_arm_conserves_energy(mj):
    q = np.radians([10.0, 30.0, 60.0, 20.0, 70.0, -15.0])
    qd = np.array([0.8, -0.6, 1.0, 1.5, -1.2, 2.0])
    zero = np.zeros(6)

    def f(state):
        return np.concatenate([state[6:], forward_dynamics(CHAIN, state[:6], state[6:], zero)])

    def energy(state):
        return _mujoco_forward(mj, state[:6], state[6:])[3].sum()

    state = np.concatenate([q, qd])
    e0 = energy(state)
    kinetic = _mujoco_forward(mj, q, qd)[3][1]
    h = 5e-4
    for _ in range(2000):  # 1 s with classical Runge-Kutta
        k1 = f(state)
        k2 = f(state + h / 2 * k1)
        k3 = f(state + h / 2 * k2)
        k4 = f(state + h * k3)
        state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert np.abs(state[6:]).max() > 0.1  # the arm did move
    assert abs(energy(state) - e0) < 1e-8 * kinetic


def _dh_frames(q):
    """Classical DH frames 0..6 of the reference's table, computed inline."""
    d = [0.675, 0.0, 0.0, 0.6, 0.0, 0.125]
    a = [0.3, 0.65, 0.155, 0.0, 0.0, 0.0]
    alpha = np.radians([-90, 0, -90, 90, -90, 0])
    theta = q + np.radians([0, -90, -90, 0, 0, 0])
    T = [np.eye(4)]
    for i in range(6):
        ct, st, ca, sa = np.cos(theta[i]), np.sin(theta[i]), np.cos(alpha[i]), np.sin(alpha[i])
        A = np.array([[ct, -st * ca, st * sa, a[i] * ct], [st, ct * ca, -ct * sa, a[i] * st], [0, sa, ca, d[i]], [0, 0, 0, 1]])
        T.append(T[-1] @ A)
    return np.array(T)


def test_chain_agrees_with_the_dh_table_and_pathlearn_kinematics(rng, r3_kinematics):
    q = rng.uniform(P.position_min, P.position_max, size=(50, 6))
    offsets = []
    for qi in q:
        rot, origin = joint_frames(CHAIN, qi)
        dh = _dh_frames(qi)
        np.testing.assert_allclose(origin[4], dh[4, :3, 3], atol=1e-12)  # wrist centre
        np.testing.assert_allclose(origin[5], dh[6, :3, 3], atol=1e-12)  # flange
        np.testing.assert_allclose(origin[4], r3_kinematics.wrist_centre(qi), atol=1e-12)
        offsets.append(rot[5].T @ dh[6, :3, :3])
    # the flange frames differ by one constant rotation
    np.testing.assert_allclose(offsets, np.broadcast_to(offsets[0], (50, 3, 3)), atol=1e-12)
    np.testing.assert_allclose(joint_frames(CHAIN, np.zeros(6))[1][4], [0.145, 0.0, 1.925], atol=1e-15)


def test_default_parameters_are_the_published_values_rotated_to_z_up():
    # Modelica RobotR3 (y up): offsets, centres of mass, (I11, I22, I33, I21) per body
    offsets = [(0, 0.351, 0), (0, 0.324, 0.3), (0, 0.65, 0), (0, 0.414, -0.155), (0, 0.186, 0), (0, 0.125, 0)]
    axes = [(0, 1, 0), (1, 0, 0), (1, 0, 0), (0, 1, 0), (1, 0, 0), (0, 1, 0)]
    coms = [(0, 0, 0), (0.172, 0.205, 0), (0.064, -0.034, 0), (0, 0, 0), (0, 0, 0), (0.05, 0.05, 0.05)]
    inertias = [
        (0.001, 1.16, 0.001, 0),
        (2.58, 0.64, 2.73, -0.46),
        (0.279, 0.245, 0.413, -0.070),
        (1.67, 0.081, 1.67, 0),
        (1.25, 0.81, 1.53, 0),
        (0.001, 0.001, 0.001, 0),
    ]
    R = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]])  # ours = R @ Modelica's
    assert np.linalg.det(R) == 1
    np.testing.assert_allclose(P.joint_offsets, np.array(offsets) @ R.T, atol=1e-15)
    np.testing.assert_allclose(P.joint_axes, np.array(axes) @ R.T, atol=1e-15)
    np.testing.assert_allclose(P.link_coms, np.array(coms) @ R.T, atol=1e-15)
    for I_ours, (i11, i22, i33, i21) in zip(P.link_inertias, inertias):
        I_m = np.array([[i11, i21, 0], [i21, i22, 0], [0, 0, i33]])
        np.testing.assert_allclose(I_ours, R @ I_m @ R.T, atol=1e-15)
    # the payload is given in the DH flange frame, 180 deg about the flange axis from joint 6's frame
    np.testing.assert_array_equal(P.flange_rotation, np.diag([-1.0, -1.0, 1.0]))
    np.testing.assert_allclose(P.flange_rotation @ P.payload_com, R @ [0.1, 0.25, 0.1], atol=1e-15)
    np.testing.assert_allclose(P.link_masses, [1, 56.5, 26.4, 28.7, 5.2, 0.5])
    np.testing.assert_allclose(P.motor_inertia * P.gear_ratio**2, [14.3, 57.3, 4.68, 1.57, 1.13, 0.42], rtol=5e-3)  # rounded in the table
    np.testing.assert_allclose(P.gear_stiffness * P.gear_ratio[:3] ** 2 / 1e3, [474, 353, 209], rtol=3e-3)


def test_changed_geometry_moves_the_simulated_flange_and_the_reported_kinematics_together(rng):
    offsets = np.array(P.joint_offsets)
    offsets[2, 2] = 0.80  # a longer upper arm
    offsets[3, 0] = -0.20  # another wrist offset
    offsets[5, 2] = 0.15  # a longer flange
    far = pl.contact.ContourContact(pl.contact.Contour((5.0, 5.0, 1.0), 0.1))  # only to give the kernel its TCP
    robot = ManutecR3(P.replace(joint_offsets=offsets), contact=far)
    default = ManutecR3()
    kin = robot.kinematics
    np.testing.assert_allclose(kin.a[1:3], [0.80, 0.20], atol=1e-15)
    chain = robot._chain
    for q in rng.uniform(P.position_min, P.position_max, size=(30, 6)):
        rot, origin = joint_frames(chain, q)
        T = kin.frames(q)[6]
        np.testing.assert_allclose(origin[5], T[:3, 3], rtol=0, atol=1e-12)  # the flange
        np.testing.assert_allclose(rot[5] @ robot.parameters.flange_rotation, T[:3, :3], rtol=0, atol=1e-12)
        np.testing.assert_allclose(tool_point(chain, robot._contact, q), kin.forward(q)[0], rtol=0, atol=1e-12)
    # and the geometry did change: the TCP at home moved by centimetres
    assert np.linalg.norm(kin.position(robot.home) - default.kinematics.position(default.home)) > 0.1


def test_payload_sits_where_the_reported_flange_frame_says(rng):
    # a light link 6 and a payload: the merged body's centre of mass is the payload's, which the
    # kinematics put at frames[6] @ payload_com
    light = P.replace(link_masses=(1.0, 56.5, 26.4, 28.7, 5.2, 1e-12), payload_mass=10.0, payload_com=(0.03, -0.02, 0.2))
    chain = numeric_model(light)[0]
    kin = pl.kinematics.Kinematics(**light.kinematics_table)
    for q in rng.uniform(P.position_min, P.position_max, size=(10, 6)):
        rot, origin = joint_frames(chain, q)
        expected = kin.frames(q)[6] @ [0.03, -0.02, 0.2, 1.0]
        np.testing.assert_allclose(origin[5] + rot[5] @ chain.coms[5], expected[:3], rtol=0, atol=1e-12)
