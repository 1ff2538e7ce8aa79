"""Section 4.2's evaluation: a known injected radial error is recovered from synthetic sensor data;
friction and the gripper's inertia do not leak into it; on the simulated robot the sensed errors
agree with the ground truth; errors."""

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.contact import Contour, ContourContact

HOME = pl.sim.ManutecR3().home


@pytest.fixture(scope="module")
def contact(r3_kinematics):
    return ContourContact(Contour.irregular(r3_kinematics.position(HOME)))


def synthetic_run(kinematics, contact, speed, error, unseen):
    """A run along the tracking path whose true TCP is off the plan by ``error(theta)`` (m) radially,
    and whose encoders miss ``unseen(theta)`` (m) of it; the sensor reads what the model says."""
    path = pl.contact.tracking_path(contact, speed)
    theta = contact.contour.angle(path.position)
    e_rho = np.column_stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)])
    p_true = path.position + error(theta)[:, None] * e_rho
    p_meas = p_true + unseen(theta)[:, None] * e_rho
    q_des = pl.paths.to_joints(path, kinematics, q0=HOME)
    q_true = pl.paths.to_joints(pl.paths.sampled(p_true, dt=path.dt), kinematics, q0=HOME)
    q_meas = pl.paths.to_joints(pl.paths.sampled(p_meas, dt=path.dt), kinematics, q0=HOME)
    qd = np.gradient(q_true, path.dt, axis=0)
    a = pl.contact.gripper_acceleration(kinematics, contact, q_true, path.dt)
    wrench = pl.contact.contact_wrench(kinematics, contact, q_true, qd) + pl.contact.gripper_wrench(kinematics, contact, q_true, a)
    return pl.Run(dt=path.dt, command=q_des, measured=q_meas, true=q_true, wrench=wrench)


def zero(theta):
    return np.zeros_like(theta)


def injected(theta):
    return 1e-4 * np.cos(3 * theta + 1.0) + 3e-5


def missed(theta):
    return 8e-5 * np.sin(2 * theta) - 2e-5


@pytest.mark.parametrize("friction", [0.0, 0.1])
def test_sensed_contour_evaluation_recovers_a_known_injected_radial_error(contact, r3_kinematics, friction):
    contact = contact.replace(friction=friction)
    runs = [
        synthetic_run(r3_kinematics, contact, 0.031, lambda th: 2e-5 * np.cos(2 * th), zero),  # reference: encoders see all
        synthetic_run(r3_kinematics, contact, 0.125, injected, missed),
        synthetic_run(r3_kinematics, contact, 0.375, injected, missed),  # 1.2 N of centripetal inertia to compensate
    ]
    ev = pl.contact.evaluate_tracking(runs, r3_kinematics, contact)
    theta = ev.angle
    first, *others = ev.tests
    assert first.contour_difference_mm is None and first.sensed_total_mm == first.measured_mm
    assert first.measured_mm == pytest.approx(first.true_mm, abs=1e-6)
    assert first.measured_mm == pytest.approx(np.mean(np.abs(2e-5 * np.cos(2 * theta))) * 1e3, abs=1e-5)
    for t in others:
        # The encoders show error + missed, the sensor finds the missed part and hence the error.
        # Tolerance 5 um: the gripper's inertia is compensated from the encoders, blind to the
        # acceleration of the missed part (4 w² 0.08 mm = 3 um at 375 mm/s); friction moves the
        # contact point along the contour where it starts and stops.
        np.testing.assert_allclose(t.measured, injected(theta) + missed(theta), rtol=0, atol=2e-7)
        np.testing.assert_allclose(t.contour - first.contour, missed(theta), rtol=0, atol=5e-6)
        np.testing.assert_allclose(t.sensed, injected(theta), rtol=0, atol=5e-6)
        np.testing.assert_allclose(t.true, injected(theta), rtol=0, atol=2e-7)
        assert t.contour_difference_mm == pytest.approx(np.mean(np.abs(missed(theta))) * 1e3, abs=2e-3)
        assert t.sensed_total_mm == pytest.approx(t.true_mm, abs=2e-3)
        assert t.measured_mm == pytest.approx(np.mean(np.abs(injected(theta) + missed(theta))) * 1e3, abs=1e-4)
    # the sensed contour is the real one (the reference's encoders see all): the irregularities
    shape = contact.contour.radius_at(theta) - contact.contour.radius
    np.testing.assert_allclose(first.contour, shape, rtol=0, atol=3e-6)
    # Figure 7: the sensed minus measured radial position, the preload of 6 mm
    assert ev.figure7_mm.shape == (3, 720)
    np.testing.assert_allclose(ev.figure7_mm[0], 6.0 + (shape - 2e-5 * np.cos(2 * theta)) * 1e3, rtol=0, atol=3e-3)


def test_without_compensating_the_gripper_inertia_the_error_would_be_a_millimetre(contact, r3_kinematics):
    run = synthetic_run(r3_kinematics, contact, 0.375, zero, zero)
    a = pl.contact.gripper_acceleration(r3_kinematics, contact, run.true, run.dt)
    centripetal = np.median(np.linalg.norm(a[:, :2], axis=1))
    assert centripetal == pytest.approx(0.375**2 / 0.119, rel=0.02)  # 1.18 m/s²
    # reading the raw wrench (weight compensated, inertia not) as deviation: about 1 mm off
    still = pl.contact.gripper_wrench(r3_kinematics, contact, run.true, np.zeros_like(a))
    raw = _with(run, wrench=run.wrench - pl.contact.gripper_wrench(r3_kinematics, contact, run.true, a) + still)
    ev = pl.contact.evaluate_tracking([run], r3_kinematics, contact)
    good = ev.tests[0]
    bad = pl.contact.evaluate_tracking([raw], r3_kinematics, contact).tests[0]
    np.testing.assert_allclose(good.contour, contact.contour.radius_at(ev.angle) - 0.125, rtol=0, atol=3e-6)
    assert np.median(np.abs(bad.contour - good.contour)) > 0.5e-3


def _with(run, **changes):
    fields = {"dt": run.dt, "command": run.command, "measured": run.measured, "true": run.true, "wrench": run.wrench}
    fields.update(changes)
    return pl.Run(**fields)


@pytest.fixture(scope="module")
def simulated(contact):
    """The simulated robot without learning along the contour at 31 and 125 mm/s (Table 3, tests 6 and 7)."""
    robot = pl.sim.ManutecR3(contact=contact)
    runs = [robot.execute(pl.paths.to_joints(pl.contact.tracking_path(contact, v), robot.kinematics, q0=HOME)) for v in (0.031, 0.125)]
    return robot, runs, pl.contact.evaluate_tracking(runs, robot.kinematics, contact)


def test_on_the_simulated_robot_the_sensed_errors_agree_with_the_truth(contact, simulated):
    robot, runs, ev = simulated
    slow, fast = ev.tests
    # what the sensor adds to the encoders is what they miss: the sensed total is the true error
    # less the reference's own unseen part (its static deflection cannot be seen)
    ideal = fast.true - (slow.true - slow.measured)
    assert np.sqrt(np.mean((fast.sensed - ideal) ** 2)) < 0.03e-3  # mm-level errors sensed to 30 um rms
    assert fast.sensed_total_mm == pytest.approx(np.mean(np.abs(ideal)) * 1e3, abs=0.01)
    assert fast.measured_mm > 0.15 and fast.measured_mm > 4 * slow.measured_mm  # the original controller lags
    # the contact held all the way round: Figure 7 stays near the 6 mm preload
    assert 4.5 < ev.figure7_mm.min() and ev.figure7_mm.max() < 7.5
    # the sensed contour is the contour's shape plus what the encoders miss (mostly the gear
    # springs' sag under gravity: 0.17 mm of true radial error at 31 mm/s)
    shape = contact.contour.radius_at(ev.angle) - contact.contour.radius
    for t in ev.tests:
        residual = t.contour - (t.measured - t.true)
        assert np.sqrt(np.mean((residual - shape) ** 2)) < 0.02e-3
        assert np.corrcoef(residual, shape)[0, 1] > 0.9


def test_table_rows_carry_the_four_numbers(simulated):
    _, _, ev = simulated
    rows = ev.table()
    assert [r["test"] for r in rows] == [1, 2]
    assert set(rows[0]) == {"test", "measured_mm", "contour_difference_mm", "sensed_total_mm", "true_mm"}
    assert rows[0]["contour_difference_mm"] is None and rows[0]["sensed_total_mm"] == rows[0]["measured_mm"]
    assert all(isinstance(rows[1][k], float) for k in ("measured_mm", "contour_difference_mm", "sensed_total_mm", "true_mm"))
    assert ev.path_radius == pytest.approx(0.119)
    assert not ev.angle.flags.writeable and not ev.tests[1].sensed.flags.writeable


def test_a_run_without_truth_has_no_true_error(contact, simulated):
    _, runs, _ = simulated
    real = _with(runs[0], true=None)
    assert pl.contact.evaluate_tracking([real], pl.kinematics.manutec_r3_kinematics(), contact).tests[0].true_mm is None


def test_bad_runs_raise_clear_errors(contact, simulated, r3_kinematics):
    _, runs, _ = simulated
    with pytest.raises(ValueError, match="runs: expected at least one Run, got none"):
        pl.contact.evaluate_tracking([], r3_kinematics, contact)
    bare = _with(runs[0], wrench=None)
    with pytest.raises(ValueError, match=r"runs\[1\]: expected a run with a force/torque sensor reading"):
        pl.contact.evaluate_tracking([runs[0], bare], r3_kinematics, contact)
    half = pl.Run(dt=0.008, command=runs[1].command[:300], measured=runs[1].measured[:300], wrench=runs[1].wrench[:300])
    with pytest.raises(ValueError, match=r"runs\[0\]: expected a run around the whole contour, but no sample lies between"):
        pl.contact.evaluate_tracking([half], r3_kinematics, contact)
    with pytest.raises(TypeError, match=r"runs\[0\]: expected a pathlearn.Run, got TimeSeries"):
        pl.contact.evaluate_tracking([runs[0].measured], r3_kinematics, contact)
    with pytest.raises(ValueError, match="cutoff: expected a frequency below the Nyquist frequency 62.5 Hz"):
        pl.contact.evaluate_tracking(runs, r3_kinematics, contact, cutoff=70.0)


def test_run_validates_its_wrench():
    u = np.zeros((4, 6))
    with pytest.raises(pl.ShapeError, match=r"wrench: expected shape \(4, 6\) \(force N, torque N m per sample\), got \(4, 3\)"):
        pl.Run(dt=0.008, command=u, measured=u, wrench=np.zeros((4, 3)))
    w = np.zeros((4, 6))
    w[2, 4] = np.nan
    with pytest.raises(pl.NonFiniteError, match="wrench: sample 2, component 4 is nan"):
        pl.Run(dt=0.008, command=u, measured=u, wrench=w)
    run = pl.Run(dt=0.008, command=u, measured=u, wrench=np.ones((4, 6)))
    assert not run.wrench.flags.writeable
