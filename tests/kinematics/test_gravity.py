"""The gravity regressor against central differences of gravity's work function and against the
simulator's own dynamics (recursive Newton-Euler of the r3's chain, payload included)."""

import numpy as np
import pytest
from urdf_files import DATA

import pathlearn as pl
from pathlearn.kinematics import GRAVITY, gravity_parameters, gravity_regressor
from pathlearn.sim._kernel import bias_forces, joint_frames


def _tilted(kin):
    """``kin`` on a base turned 0.4 rad about x and moved: joint 1 no longer along gravity."""
    c, s = np.cos(0.4), np.sin(0.4)
    base = np.array([[1.0, 0, 0, 0.1], [0, c, -s, -0.2], [0, s, c, 0.3], [0, 0, 0, 1]])
    return pl.kinematics.Kinematics(d=kin.d, a=kin.a, alpha=kin.alpha, theta_offset=kin.theta_offset, base=base)


def _arms():
    r3 = pl.kinematics.manutec_r3_kinematics()
    return {"r3": r3, "r3 tilted": _tilted(r3), "ur5e urdf": pl.kinematics.from_urdf(DATA / "ur5e.urdf")}


def _work(kin, q, pi, g):
    """Gravity's work function g . sum_i (m_i p_i + R_i m_i c_i) at one configuration, from the frames."""
    T = kin.frames(q)
    p = pi.reshape(6, 4)
    return sum(g @ (p[i, 0] * T[i + 1, :3, 3] + T[i + 1, :3, :3] @ p[i, 1:]) for i in range(6))


@pytest.mark.parametrize("arm", sorted(_arms()))
def test_regressor_is_the_gradient_of_gravity_work(arm, rng):
    kin = _arms()[arm]
    g = np.array([0.3, -0.5, -9.7])
    h = 1e-6
    for _ in range(5):
        pi = gravity_parameters(rng.uniform(0.5, 30.0, 6), rng.uniform(-0.3, 0.3, (6, 3)))
        q = rng.uniform(-2.0, 2.0, 6)
        numeric = np.array([(_work(kin, q + h * e, pi, g) - _work(kin, q - h * e, pi, g)) / (2 * h) for e in np.eye(6)])
        tau = gravity_regressor(kin, q, gravity=g) @ pi
        np.testing.assert_allclose(tau, numeric, rtol=0, atol=1e-7 * np.abs(numeric).max())


def test_simulator_gravity_is_the_regressor_times_the_r3s_parameters(rng):
    # The simulator's recursive Newton-Euler at zero speed and acceleration holds the arm: its
    # bias forces are minus gravity's torques. Its bodies are the links with the payload merged
    # into link 6 (numeric_model); the motors add inertia but no mass. Their centres of mass,
    # given in the chain's joint frames, are moved into the DH frames at one configuration.
    robot = pl.sim.ManutecR3(seed=0)
    kin, chain = robot.kinematics, robot._chain
    q_ref = rng.uniform(-1.0, 1.0, 6)
    R, o = joint_frames(chain, q_ref)
    com = o + np.einsum("nij,nj->ni", R, chain.coms)  # world
    T = kin.frames(q_ref)
    coms_dh = np.array([T[i + 1, :3, :3].T @ (com[i] - T[i + 1, :3, 3]) for i in range(6)])
    pi = gravity_parameters(chain.masses, coms_dh)
    p = robot.parameters
    assert chain.masses[-1] == p.link_masses[-1] + p.payload_mass and np.array_equal(chain.gravity, [0.0, 0.0, -p.gravity])
    q = rng.uniform(-2.0, 2.0, (200, 6))
    Y = gravity_regressor(kin, q)
    hold = np.array([bias_forces(chain, qk, np.zeros(6)) for qk in q])
    np.testing.assert_allclose(-np.einsum("njc,c->nj", Y, pi), hold, rtol=0, atol=1e-12 * np.abs(hold).max())
    # the payload's centre of mass, given in the DH flange frame, is where the chain puts it
    m6 = chain.masses[-1]
    parts = p.link_masses[-1] * (T[6, :3, :3].T @ (o[5] + R[5] @ p.link_coms[-1] - T[6, :3, 3])) + p.payload_mass * np.asarray(p.payload_com)
    np.testing.assert_allclose(pi[-3:], parts, atol=1e-12 * m6)


def test_columns_of_links_before_a_joint_are_zero_and_joint_1_of_the_r3_feels_no_gravity(rng):
    kin = pl.kinematics.manutec_r3_kinematics()
    Y = gravity_regressor(kin, rng.uniform(-2, 2, (50, 6)))
    for j in range(6):
        assert np.all(Y[:, j, : 4 * j] == 0.0)
        assert np.abs(Y[:, j, 4 * j :]).max() > 0 or j == 0
    np.testing.assert_allclose(Y[:, 0], 0.0, atol=1e-14)  # joint 1 turns about the vertical
    assert np.abs(gravity_regressor(_tilted(kin), rng.uniform(-2, 2, (5, 6)))[:, 0]).max() > 1.0


def test_regressor_shapes_default_gravity_and_inputs_unchanged(rng):
    kin = pl.kinematics.manutec_r3_kinematics()
    q = rng.uniform(-1, 1, (7, 6))
    before = q.copy()
    Y = gravity_regressor(kin, q)
    assert Y.shape == (7, 6, 24) and gravity_regressor(kin, q[3]).shape == (6, 24)
    np.testing.assert_array_equal(gravity_regressor(kin, q[3]), Y[3])
    np.testing.assert_array_equal(Y, gravity_regressor(kin, q, gravity=GRAVITY))
    np.testing.assert_allclose(gravity_regressor(kin, q, gravity=(0, 0, -1.0)) * 9.81, Y, rtol=1e-15, atol=1e-12)
    np.testing.assert_array_equal(q, before)
    assert gravity_regressor(kin, np.zeros((0, 6))).shape == (0, 6, 24)
    # rows of many samples are those of each sample alone (frames are chunked)
    long = rng.uniform(-1, 1, (5000, 6))
    np.testing.assert_array_equal(gravity_regressor(kin, long)[4999], gravity_regressor(kin, long[4999]))


@pytest.mark.parametrize(
    "args, kwargs, error, match",
    [
        (("arm", np.zeros(6)), {}, TypeError, "kinematics: expected a pathlearn.kinematics.Kinematics, got str"),
        ((None, np.zeros((3, 5))), {}, pl.ShapeError, "q: expected 6 joints"),
        ((None, np.full(6, np.nan)), {}, pl.NonFiniteError, "q: sample 0, joint 0 is nan"),
        ((None, np.zeros(6)), {"gravity": (0, -9.81)}, pl.ShapeError, "gravity"),
        ((None, np.zeros(6)), {"gravity": (0, 0, np.inf)}, pl.NonFiniteError, "gravity"),
    ],
)
def test_bad_regressor_input(args, kwargs, error, match):
    kin = pl.kinematics.manutec_r3_kinematics()
    args = (kin if args[0] is None else args[0], *args[1:])
    with pytest.raises(error, match=match):
        gravity_regressor(*args, **kwargs)


def test_bad_parameters():
    with pytest.raises(pl.ShapeError, match="coms: expected shape \\(6, 3\\)"):
        gravity_parameters(np.ones(6), np.zeros((5, 3)))
    with pytest.raises(pl.ShapeError, match="masses"):
        gravity_parameters(np.ones(5), np.zeros((6, 3)))
