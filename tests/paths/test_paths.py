import numpy as np
import pytest

import pathlearn as pl
from pathlearn.errors import LimitError, NonFiniteError, ShapeError

HOME = pl.kinematics.MANUTEC_R3_HOME


@pytest.fixture(scope="module")
def centre():
    return pl.kinematics.manutec_r3_kinematics().position(HOME) + [0.0, 0.15, 0.0]


@pytest.mark.parametrize("plane", ["horizontal", "vertical", "xz"])
def test_circle_geometry_speed_and_rest(centre, plane):
    path = pl.paths.circle(center=centre, radius=0.15, speed=0.5, plane=plane, turns=2)
    r = np.linalg.norm(path.position - centre, axis=1)
    np.testing.assert_allclose(r, 0.15, atol=1e-12)
    normal = np.cross(*[np.array(a) for a in pl.paths.PLANES[plane]])
    np.testing.assert_allclose((path.position - centre) @ normal, 0.0, atol=1e-12)
    v = np.gradient(path.position, path.dt, axis=0)
    speed = np.linalg.norm(v, axis=1)
    assert abs(speed.max() - 0.5) < 1e-3  # reaches the requested speed (central differences)
    assert speed[:1].max() < 1e-4 and speed[-60:].max() < 1e-12  # starts and stops at rest
    np.testing.assert_allclose(path.position[0], path.position[-1], atol=1e-12)  # whole turns
    assert abs(path.length - 2 * 2 * np.pi * 0.15) < 1e-4


def test_profile_limits_acceleration_and_jerk():
    dt = 0.001
    s = pl.paths.cycloidal_profile(1.0, speed=0.5, accel=2.0, dt=dt)
    a = np.diff(s, 2) / dt**2
    j = np.diff(s, 3) / dt**3
    assert np.abs(a).max() <= 2.0 * (1 + 1e-3)
    T = 2 * 0.5 / 2.0
    assert np.abs(j).max() <= 2 * np.pi * 2.0 / T * (1 + 1e-2)
    assert s[0] == 0.0 and s[-1] == 1.0 and np.all(np.diff(s) >= 0)


def test_short_path_lowers_the_cruise_speed():
    s = pl.paths.cycloidal_profile(0.01, speed=1.0, accel=2.0, dt=0.001)
    v = np.diff(s) / 0.001
    assert v.max() <= np.sqrt(0.01 * 2.0) * 1.001
    assert s[-1] == 0.01


def test_rectangle_length_corners_and_speed(centre):
    rc = 0.03
    path = pl.paths.rectangle(center=centre, width=0.4, height=0.2, speed=0.375, corner_radius=rc, settle=0.0, dt=0.001)
    reach = pl.paths.corner_reach(rc)
    # straight edges shortened by the blends, plus four clothoid pairs of length pi * rc each
    expected = 2 * (0.4 + 0.2) - 8 * reach + 4 * np.pi * rc
    assert 0 < expected - path.length < 1e-5  # the polyline through the samples cuts curves a little short
    rel = path.position - centre
    assert np.abs(rel[:, 0]).max() <= 0.2 and np.abs(rel[:, 1]).max() <= 0.1
    np.testing.assert_allclose(rel[:, 2], 0.0, atol=1e-12)
    assert abs(path.speed.max() - 0.375) < 1e-3
    # continuous curvature: the acceleration peaks at speed²/rc without jumps
    acc = np.linalg.norm(np.diff(path.position, 2, axis=0), axis=1) / path.dt**2
    assert acc.max() == pytest.approx(0.375**2 / rc, rel=5e-3)  # sampled near the peak
    assert np.abs(np.diff(acc)).max() < 0.05 * acc.max()
    step = np.linalg.norm(np.diff(path.position, axis=0), axis=1)
    assert step.max() <= 0.375 * path.dt * (1 + 1e-6)  # no gap where segments join


def test_line_and_sampled(centre):
    path = pl.paths.line(centre, centre + [0.2, 0, 0], speed=0.25, settle=0.1)
    np.testing.assert_allclose(path.position[-1], centre + [0.2, 0, 0])
    again = pl.paths.sampled(path.position, dt=path.dt, orientation="downside")
    np.testing.assert_array_equal(again.position, path.position)


def test_concatenate_requires_continuity(centre):
    a = pl.paths.circle(center=centre, radius=0.1, speed=0.3, settle=0.0)
    b = pl.paths.circle(center=centre, radius=0.1, speed=0.3, plane="xz", start_angle=-np.pi / 2, settle=0.0)
    # both start at centre - 0.1 * (their second axis): y for the horizontal circle, z for xz
    with pytest.raises(ValueError, match=r"paths\[1\]: starts .* mm away"):
        pl.paths.concatenate(a, b)
    c = pl.paths.circle(center=a.position[0] + [0, 0, 0.1], radius=0.1, speed=0.3, plane="vertical", settle=0.0)
    joined = pl.paths.concatenate(a, c)
    assert joined.n_samples == a.n_samples + c.n_samples - 1


def test_bad_path_input():
    with pytest.raises(NonFiniteError, match="positions: sample 1, coordinate 2"):
        pl.paths.sampled([[0, 0, 0], [0, 0, np.nan]], dt=0.008)
    with pytest.raises(ShapeError, match="positions: expected 3 coordinates"):
        pl.paths.sampled(np.zeros((4, 2)), dt=0.008)
    with pytest.raises(ValueError, match="plane: expected one of"):
        pl.paths.circle(center=(1, 0, 1), radius=0.1, speed=0.2, plane="diagonal")
    with pytest.raises(ValueError, match="radius: expected a finite number > 0"):
        pl.paths.circle(center=(1, 0, 1), radius=-0.1, speed=0.2)
    with pytest.raises(ValueError, match="orientation: expected one of"):
        pl.paths.circle(center=(1, 0, 1), radius=0.1, speed=0.2, orientation="sideways")
    with pytest.raises(ValueError, match="corner_radius: expected at most 0.0267"):
        pl.paths.rectangle(center=(1, 0, 1), width=0.1, height=0.1, speed=0.2, corner_radius=0.03)


def test_to_joints_follows_the_path(centre):
    kin = pl.kinematics.manutec_r3_kinematics()
    path = pl.paths.circle(center=centre, radius=0.15, speed=0.5)
    q = pl.paths.to_joints(path, kin, q0=HOME)
    p, R = kin.forward(q)
    np.testing.assert_allclose(p, path.position, atol=1e-10)
    np.testing.assert_allclose(R, path.rotation, atol=1e-10)
    assert np.abs(np.diff(q, axis=0)).max() < 0.05
    np.testing.assert_allclose(q[:, 3], 0.0, atol=1e-12)  # constant orientation: joint 4 not moved
    np.testing.assert_array_equal(kin.branch(q[0]), kin.branch(HOME))


def test_to_joints_names_sample_and_joint_outside_limits(centre):
    kin = pl.kinematics.manutec_r3_kinematics()
    path = pl.paths.circle(center=centre, radius=0.15, speed=0.5)
    q = pl.paths.to_joints(path, kin, q0=HOME)
    q_min, q_max = q.min(axis=0), q.max(axis=0)
    narrow = pl.kinematics.manutec_r3_kinematics(position_min=q_min - 1, position_max=q_max - [0, 0, 0.01, 0, 0, 0] + [1, 1, 0, 1, 1, 1])
    with pytest.raises(LimitError, match=r"path: sample \d+, joint 2"):
        pl.paths.to_joints(path, narrow, q0=HOME)
    slow = pl.JointLimits(position_min=-np.full(6, 6.0), position_max=np.full(6, 6.0), speed=[3, 0.1, 5, 3, 3, 4], acceleration=np.full(6, 60.0))
    with pytest.raises(LimitError, match="path: the speed from sample .* on joint 1"):
        pl.paths.to_joints(path, kin, q0=HOME, limits=slow)
    with pytest.raises(LimitError, match="out of the arm's reach"):
        pl.paths.to_joints(pl.paths.circle(center=(3.0, 0, 1.0), radius=0.1, speed=0.2), kin)


@pytest.fixture
def short_line():
    p = np.zeros((10, 3))
    p[:, 0] = np.linspace(1.0, 1.1, 10)
    return p


def test_every_rotation_of_a_path_is_checked(short_line):
    R = pl.paths.ORIENTATIONS["downside"]
    with pytest.raises(ValueError, match=r"rotation: sample 0: expected a rotation matrix \(orthonormal to 1e-06, det \+1\), got max \|R\^T R - I\| = 1\b"):
        pl.paths.Path(dt=0.008, position=short_line, rotation=np.zeros((10, 3, 3)))
    scaled = np.tile(R, (10, 1, 1))
    scaled[4] *= 1.01
    with pytest.raises(ValueError, match=r"rotation: sample 4: .* got max \|R\^T R - I\| = 0.0201"):
        pl.paths.Path(dt=0.008, position=short_line, rotation=scaled)
    with pytest.raises(ValueError, match=r"orientation: sample 4: .* = 0.0201"):
        pl.paths.sampled(short_line, dt=0.008, orientation=scaled)
    reflected = np.tile(R, (10, 1, 1))
    reflected[9] = -reflected[9]
    with pytest.raises(ValueError, match=r"orientation: sample 9: .* det R = -1 \(a reflection\)"):
        pl.paths.sampled(short_line, dt=0.008, orientation=reflected)
    with pytest.raises(ValueError, match=r"^orientation: expected a rotation matrix .* = 0.0201"):
        pl.paths.sampled(short_line, dt=0.008, orientation=1.01 * R)
    with pytest.raises(ShapeError, match=r"orientation: expected shape \(3, 3\) or \(10, 3, 3\), got \(9, 3, 3\)"):
        pl.paths.sampled(short_line, dt=0.008, orientation=np.tile(R, (9, 1, 1)))


def test_non_finite_orientation_names_its_sample(short_line):
    R = np.tile(pl.paths.ORIENTATIONS["upside"], (10, 1, 1))
    R[5, 2, 1] = np.nan
    before = R.copy()
    with pytest.raises(NonFiniteError, match=r"orientation: sample 5: element \[2, 1\] is nan"):
        pl.paths.sampled(short_line, dt=0.008, orientation=R)
    np.testing.assert_array_equal(R, before)


def test_valid_rotations_are_kept(short_line, rng):
    # per-sample rotations, slightly off orthonormal within the tolerance, are stored as given
    angles = np.linspace(0.0, 1.0, 10)
    R = np.zeros((10, 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = np.cos(angles), -np.sin(angles), np.sin(angles), np.cos(angles), 1.0
    R *= 1 + 4e-7
    path = pl.paths.sampled(short_line, dt=0.008, orientation=R)
    np.testing.assert_array_equal(path.rotation, R)
    assert not path.rotation.flags.writeable and not np.shares_memory(path.rotation, R)
    constant = pl.paths.sampled(short_line, dt=0.008, orientation="upside")
    np.testing.assert_array_equal(constant.rotation, np.tile(pl.paths.ORIENTATIONS["upside"], (10, 1, 1)))
    assert not constant.rotation.flags.writeable


def test_too_many_samples_are_refused_before_allocating():
    import tracemalloc

    tracemalloc.start()
    with pytest.raises(ValueError, match=r"dt: would need 3.34e\+08 samples for 3.342 s of motion every 1e-08 s, more than the maximum 1e\+07"):
        pl.paths.circle(center=(1, 0, 1), radius=0.1, speed=0.2, dt=1e-8)
    with pytest.raises(ValueError, match=r"settle: would need 1.25e\+10 samples"):
        pl.paths.line((1, 0, 1), (1.1, 0, 1), speed=0.2, settle=1e8)
    with pytest.raises(ValueError, match="dt: would need"):
        pl.paths.cycloidal_profile(1.0, 1.0, 1.0, 1e-300)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 10e6  # bytes: none of the arrays was allocated


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(speed="fast"), ValueError, "speed: expected a real number, got 'fast'"),
        (dict(speed=None), ValueError, "speed: expected a number, got None"),
        (dict(speed=0.2, accel="high"), ValueError, "accel: expected a real number"),
        (dict(speed=0.2, dt=None), ValueError, "dt: expected a number, got None"),
        (dict(speed=0.2, start_angle="north"), ValueError, "start_angle: expected a finite angle in rad, got 'north'"),
        (dict(speed=0.2, clockwise=1), TypeError, "clockwise: expected True or False, got 1"),
        (dict(speed=0.2, name=5), TypeError, "name: expected a str or None, got int"),
        (dict(speed=0.2, orientation=None), TypeError, "orientation: expected one of"),
        (dict(speed=0.2, turns="two"), ValueError, "turns: expected a real number"),
    ],
)
def test_bad_circle_arguments_are_named(kwargs, error, message):
    with pytest.raises(error, match=message):
        pl.paths.circle(center=(1, 0, 1), radius=0.1, **kwargs)


def test_bad_line_and_rectangle_arguments_are_named():
    with pytest.raises(ValueError, match="speed: expected a real number, got 'fast'"):
        pl.paths.line((1, 0, 1), (1.1, 0, 1), speed="fast")
    with pytest.raises(ValueError, match="speed: expected a number, got None"):
        pl.paths.rectangle((1, 0, 1), 0.3, 0.2, speed=None)
    with pytest.raises(TypeError, match="name: expected a str"):
        pl.paths.Path(dt=0.008, position=np.zeros((2, 3)), rotation="downside", name=3)


@pytest.mark.parametrize("shape", [pl.paths.circle, pl.paths.line, pl.paths.rectangle])
def test_docstrings_state_the_default_period(shape):
    import inspect

    assert inspect.signature(shape).parameters["dt"].default == 0.008
    doc = " ".join(shape.__doc__.split())
    assert "dt : float, s, default 0.008" in doc and "must be the period of the robot that will follow the path (``robot.dt``)" in doc
    assert "resampling is explicit" in doc


def test_profile_docstring_states_the_robot_period():
    doc = " ".join(pl.paths.cycloidal_profile.__doc__.split())
    assert "default 0.008 s" in doc and "it must be the robot's command period ``robot.dt``" in doc


def test_unwrapping_in_chunks_equals_one_pass_and_names_the_jump(monkeypatch):
    from pathlearn.paths import joints

    rng = np.random.default_rng(0)
    wrapped = np.angle(np.exp(1j * np.cumsum(rng.normal(0.0, 0.05, (2500, 6)), axis=0)))
    monkeypatch.setattr(joints, "_CHUNK", 1000)  # three chunks
    q = wrapped.copy()
    joints._unwrap_in_place(q)
    np.testing.assert_allclose(q, np.unwrap(wrapped, axis=0), rtol=0, atol=1e-12)
    jumped = np.unwrap(wrapped, axis=0)
    jumped[1500:, 4] += 1.0
    with pytest.raises(pl.LimitError, match="path: joint 4 jumps by 1.0.* rad from sample 1499 to 1500"):
        joints._unwrap_in_place(jumped)
