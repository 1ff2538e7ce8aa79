"""The contour, the compliant sensor and their contact: hand-computed cases, identities, errors."""

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.contact import CompliantSensor, Contour, ContourContact

HOME = pl.sim.ManutecR3().home


def test_contour_radius_slope_and_penetration_by_hand():
    c = Contour(centre=(1.0, 2.0, 0.5), radius=0.1, orders=(2, 5), amplitudes=(2e-5, 1e-5), phases=(0.0, np.pi / 2))
    theta = np.array([0.0, np.pi / 4, np.pi / 2])
    # r = R + 2e-5 cos(2 th) + 1e-5 cos(5 th + pi/2) = R + 2e-5 cos(2 th) - 1e-5 sin(5 th)
    np.testing.assert_allclose(c.radius_at(theta), 0.1 + 2e-5 * np.cos(2 * theta) - 1e-5 * np.sin(5 * theta), rtol=0, atol=1e-17)
    np.testing.assert_allclose(c.slope_at(theta), -4e-5 * np.sin(2 * theta) - 5e-5 * np.cos(5 * theta), rtol=0, atol=1e-17)
    # a point 3 mm inside the disc at 90 deg, and one 2 mm outside at 0 deg
    points = [[1.0, 2.0 + 0.1 - 3e-5 - 0.003, 0.7], [1.0 + 0.1 + 2e-5 + 0.002, 2.0, 0.0]]
    np.testing.assert_allclose(c.penetration(points), [0.003, -0.002], rtol=0, atol=1e-15)
    inside = Contour(centre=(1.0, 2.0, 0.5), radius=0.1, orders=(2, 5), amplitudes=(2e-5, 1e-5), phases=(0.0, np.pi / 2), side="inside")
    np.testing.assert_allclose(inside.penetration(points), [-0.003, 0.002], rtol=0, atol=1e-15)
    np.testing.assert_allclose(c.angle(points), [np.pi / 2, 0.0], rtol=0, atol=1e-15)
    assert (c.sign, inside.sign) == (1.0, -1.0)


def test_penetration_gradient_against_finite_differences(rng):
    c = Contour.irregular((1.1, 0.0, 1.0), radius=0.12, seed=3)
    points = c.centre + np.column_stack([rng.uniform(-0.2, 0.2, (20, 2)), rng.uniform(-0.1, 0.1, 20)])
    h = 1e-7
    fd = np.stack([(c.penetration(points + h * e) - c.penetration(points - h * e)) / (2 * h) for e in np.eye(3)], axis=1)
    np.testing.assert_allclose(c.penetration_gradient(points), fd, rtol=0, atol=1e-7)


def test_fourier_coefficients_give_the_same_radius(rng):
    c = Contour.irregular((0.0, 0.0, 0.0), radius=0.125, orders=(2, 3, 3, 7), seed=1)  # a repeated order adds up
    A, B = c.fourier_coefficients()
    theta = rng.uniform(-np.pi, np.pi, 50)
    m = np.arange(A.size)
    series = c.radius + np.cos(np.outer(theta, m)) @ A + np.sin(np.outer(theta, m)) @ B
    np.testing.assert_allclose(series, c.radius_at(theta), rtol=0, atol=1e-16)
    assert A.size == 8 and A[0] == B[0] == 0.0


def test_irregular_contour_is_fixed_by_its_seed_and_small():
    a = Contour.irregular((1.0, 0.0, 1.0))
    b = Contour.irregular((1.0, 0.0, 1.0))
    c = Contour.irregular((1.0, 0.0, 1.0), seed=1)
    np.testing.assert_array_equal(a.amplitudes, b.amplitudes)
    np.testing.assert_array_equal(a.phases, b.phases)
    assert np.any(a.phases != c.phases)
    np.testing.assert_array_equal(a.orders, np.arange(2, 9))
    assert np.all((1e-5 <= a.amplitudes) & (a.amplitudes <= 3e-5))  # 0.01 to 0.03 mm
    assert (a.radius, a.side) == (0.125, "outside")
    nominal = a.nominal()
    np.testing.assert_array_equal(nominal.radius_at(np.linspace(0, 6, 7)), 0.125)
    assert a.amplitudes.size == 7  # untouched


def test_sensor_force_is_stiffness_times_deflection_by_hand():
    sensor = CompliantSensor()
    # the paper's elasticities: 2.5 N/mm and 0.5 N m/mm with respect to the contact point
    assert sensor.translational_stiffness == 2500.0 and sensor.rotational_stiffness == 500.0
    # a lever of 0.25 m: 1/2.5 + 0.25/0.5 = 0.9 mm/N
    assert sensor.normal_stiffness((0.0, 0.0, 0.25)) == pytest.approx(1 / 0.0009)
    assert sensor.normal_stiffness((0.0, 0.0, 0.0)) == pytest.approx(2500.0)
    # F = 10/3 N sideways at the tip 0.25 m below the sensor: 4/3 mm from the force, 5/3 mm from
    # the torque of 5/6 N m, together the 3 mm the tip was pressed in
    f = np.array([[10 / 3, 0.0, 0.0]])
    r = np.array([[0.0, 0.0, -0.25]])
    tau = np.cross(r, f)
    np.testing.assert_allclose(tau, [[0.0, -5 / 6, 0.0]], atol=1e-15)
    np.testing.assert_allclose(sensor.deviation(f, tau, r), [[0.003, 0.0, 0.0]], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(sensor.deviation(f, np.zeros((1, 3)), np.zeros((1, 3))), [[4 / 3 * 1e-3, 0.0, 0.0]], rtol=1e-12)
    # along the tool axis only the translation gives: 2.5 N/mm
    np.testing.assert_allclose(sensor.deviation([[0.0, 0.0, 5.0]], [[0.0, 0.0, 0.0]], r), [[0.0, 0.0, 0.002]], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("side", ["outside", "inside"])
def test_contact_force_is_stiffness_times_penetration_on_the_robot(r3_kinematics, side):
    tcp = r3_kinematics.position(HOME)
    sign = 1.0 if side == "outside" else -1.0
    # the contour's axis 0.117 m from the TCP along +y: the TCP presses 3 mm into a 0.12 m rim
    contour = Contour(centre=tcp + [0.0, sign * 0.117, 0.0], radius=0.12 if side == "outside" else 0.114, side=side)
    contact = ContourContact(contour, friction=0.3)
    force = contact.force(r3_kinematics, HOME)[0]
    k = 1 / 0.0009  # N/m
    expected = 0.003 * k * np.array([0.0, -1.0, 0.0])  # pushed out of the material: away from the disc, towards the ring's axis
    np.testing.assert_allclose(force, expected, rtol=1e-9, atol=1e-12)
    assert np.linalg.norm(force) == pytest.approx(3.3333333, rel=1e-6)
    # the sensor turns the reading back into the 3 mm the tip gave way
    w = pl.contact.contact_wrench(r3_kinematics, contact, HOME)
    flange = r3_kinematics.frames(HOME)[6, :3, 3]
    delta = contact.sensor.deviation(w[:, :3], w[:, 3:], tcp - flange)[0]
    np.testing.assert_allclose(delta, expected / k, rtol=1e-9, atol=1e-15)
    assert delta @ [0.0, -1.0, 0.0] == pytest.approx(0.003, rel=1e-9)
    # out of contact: nothing
    assert not contact.force(r3_kinematics, HOME + [-0.03, 0, 0, 0, 0, 0]).any()  # 33 mm towards -y


def test_friction_is_mu_times_normal_force_against_the_sliding(r3_kinematics):
    tcp = r3_kinematics.position(HOME)
    contact = ContourContact(Contour(centre=tcp + [0.0, 0.117, 0.0], radius=0.12), friction=0.25)
    qd = np.linalg.solve(r3_kinematics.jacobian(HOME), [0.1, 0.0, 0.0, 0.0, 0.0, 0.0])  # along the rim
    f = contact.force(r3_kinematics, HOME, qd)[0] - contact.force(r3_kinematics, HOME)[0]
    normal = np.linalg.norm(contact.force(r3_kinematics, HOME)[0])
    np.testing.assert_allclose(f, [-0.25 * normal * 0.1 / np.hypot(0.1, 1e-3), 0.0, 0.0], rtol=1e-9, atol=1e-9)


def test_path_radius_and_set_up_defaults():
    contour = Contour.irregular((1.0, 0.0, 1.0))
    contact = ContourContact(contour)
    assert (contact.friction, contact.preload, contact.slip_speed) == (0.1, 0.006, 1e-3)
    assert contact.path_radius == pytest.approx(0.119)
    assert ContourContact(Contour((1.0, 0.0, 1.0), 0.125, side="inside")).path_radius == pytest.approx(0.131)
    assert contact.sensor.gripper_mass == 1.0
    np.testing.assert_array_equal(contact.sensor.gripper_com, [0.0, 0.0, 0.125])
    assert contact.nominal().contour.amplitudes.size == 0
    assert contact.replace(friction=0.0).friction == 0.0 and contact.friction == 0.1


@pytest.mark.parametrize(
    ("make", "error", "match"),
    [
        (lambda: Contour((1.0, 0.0), 0.1), pl.ShapeError, r"centre: expected 3 values, got 2"),
        (lambda: Contour(1.0, 0.1), pl.ShapeError, r"centre: expected a point of shape \(3,\), got shape \(\)"),
        (lambda: Contour((1.0, 0.0, 1.0), -0.1), ValueError, r"radius: expected a finite number > 0"),
        (
            lambda: Contour((1.0, 0.0, 1.0), 0.1, orders=(2, 3), amplitudes=(1e-5,), phases=(0, 0)),
            pl.ShapeError,
            r"amplitudes: expected 2 values like orders, got 1",
        ),
        (lambda: Contour((1.0, 0.0, 1.0), 0.1, orders=(0,), amplitudes=(1e-5,), phases=(0,)), ValueError, r"orders\[0\]: expected an integer >= 1"),
        (lambda: Contour((1.0, 0.0, 1.0), 0.1, orders=(2,), amplitudes=(-1e-5,), phases=(0,)), ValueError, r"amplitudes: expected values >= 0"),
        (lambda: Contour((1.0, 0.0, 1.0), 0.1, orders=(2,), amplitudes=(0.01,), phases=(0,)), ValueError, r"amplitudes: expected small irregularities"),
        (lambda: Contour((1.0, 0.0, 1.0), 0.1, side="above"), ValueError, r"side: expected one of \['inside', 'outside'\], got 'above'"),
        (lambda: CompliantSensor(translational_stiffness=0.0), ValueError, r"translational_stiffness: expected a finite number > 0"),
        (lambda: CompliantSensor(gripper_mass=-1.0), ValueError, r"gripper_mass: expected a finite number >= 0"),
        (lambda: CompliantSensor(gripper_com=(0.0, 0.1)), pl.ShapeError, r"gripper_com: expected 3 values"),
        (lambda: ContourContact("disc"), TypeError, r"contour: expected a pathlearn.contact.Contour, got str"),
        (lambda: ContourContact(Contour((1.0, 0.0, 1.0), 0.1), sensor=2.5), TypeError, r"sensor: expected a pathlearn.contact.CompliantSensor, got float"),
        (lambda: ContourContact(Contour((1.0, 0.0, 1.0), 0.1), friction=-0.1), ValueError, r"friction: expected a finite number >= 0"),
        (lambda: ContourContact(Contour((1.0, 0.0, 1.0), 0.1), preload=0.06), ValueError, r"preload: expected less than half the contour radius"),
        (lambda: ContourContact(Contour((1.0, 0.0, 1.0), 0.1), preload=0.0), ValueError, r"preload: expected a finite number > 0"),
    ],
)
def test_bad_set_ups_raise_clear_errors(make, error, match):
    with pytest.raises(error, match=match):
        make()


def test_model_objects_are_read_only_and_leave_inputs_alone():
    centre = np.array([1.0, 0.0, 1.0])
    contour = Contour.irregular(centre)
    centre[0] = 5.0
    assert contour.centre[0] == 1.0
    with pytest.raises(ValueError, match="read-only"):
        contour.amplitudes[0] = 1.0
    with pytest.raises(AttributeError):
        contour.radius = 0.2
