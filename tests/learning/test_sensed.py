"""What the learner learns from a TCP sensor: the sensed error in joint terms (hand cases)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import pathlearn as pl
from pathlearn.learning.sensed import ARM_JOINTS, sensed_errors

KIN = pl.kinematics.manutec_r3_kinematics()
DT = 0.008


def _poses(n: int = 60, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    return np.radians([0.0, 20.0, 70.0, 0.0, 60.0, 0.0]) + 0.2 * np.sin(2 * np.pi * 0.8 * t[:, None] + rng.uniform(0, 6, 6))


def _quat(R: np.ndarray) -> np.ndarray:
    xyzw = Rotation.from_matrix(R).as_quat()
    return xyzw[:, [3, 0, 1, 2]]


def test_a_sensor_that_sees_what_the_encoders_predict_leaves_the_encoder_errors():
    q_des = _poses()
    measured = q_des + 1e-3 * np.random.default_rng(1).normal(size=q_des.shape)
    view = sensed_errors(KIN, q_des, measured, KIN.position(measured), np.ones(len(q_des), bool), joints=ARM_JOINTS, dt=DT, bandwidth=None)
    np.testing.assert_allclose(view.joint, q_des - measured, rtol=0, atol=1e-12)
    np.testing.assert_allclose(view.position, KIN.position(measured), rtol=0, atol=1e-15)


@pytest.mark.parametrize("orientation", [False, True])
def test_the_sensed_error_is_the_true_joint_error_to_first_order(orientation):
    """Links deflected by d from the encoders (the arm only for a position sensor, every joint
    for a pose sensor): the learner's error is q_des - (measured + d), up to second order in the
    errors: ten times smaller errors leave a residual about a hundred times smaller."""
    rng = np.random.default_rng(2)
    q_des = _poses()
    offset, deflection = 2e-4 * rng.normal(size=q_des.shape), 1e-4 * rng.normal(size=q_des.shape)
    joints = tuple(range(6)) if orientation else ARM_JOINTS
    if not orientation:
        deflection[:, 3:] = 0.0
    residuals = []
    for scale in (1.0, 0.1):
        measured, d = q_des + scale * offset, scale * deflection
        p, R = KIN.forward(measured + d)
        view = sensed_errors(
            KIN, q_des, measured, p, np.ones(len(q_des), bool), joints=joints, dt=DT, bandwidth=None, orientation=_quat(R) if orientation else None
        )
        residuals.append(np.max(np.abs(view.joint - (q_des - measured - d))))
        assert np.max(np.abs(view.joint - (q_des - measured))) > 0.5 * scale * np.max(np.abs(deflection))  # the deflection was seen
    assert residuals[0] < 1e-6 and residuals[1] < residuals[0] / 50
    assert np.all(view.noise_gain[list(joints)] > 0) and np.all(np.delete(view.noise_gain, joints) == 0)


def test_rows_the_sensor_missed_are_filled_from_the_rows_around():
    q_des = _poses()
    measured = q_des.copy()
    t = np.arange(len(q_des)) * DT
    shift = np.column_stack([1e-4 * t, np.zeros_like(t), -2e-4 * t])  # what the encoders miss, linear in time
    p = KIN.position(measured) + shift
    valid = np.ones(len(q_des), bool)
    valid[[0, 1, 20, 21, 22, 40]] = False
    seen = sensed_errors(KIN, q_des, measured, np.where(valid[:, None], p, np.nan), valid, joints=ARM_JOINTS, dt=DT, bandwidth=None)
    full = sensed_errors(KIN, q_des, measured, p, np.ones(len(q_des), bool), joints=ARM_JOINTS, dt=DT, bandwidth=None)
    inside = np.arange(len(q_des)) >= 2  # before the first valid row the difference is held
    np.testing.assert_allclose(seen.joint[inside], full.joint[inside], rtol=0, atol=1e-12)
    np.testing.assert_allclose(seen.position[inside], p[inside], rtol=0, atol=1e-15)
    assert np.isfinite(seen.joint).all()


def test_the_low_pass_keeps_a_static_offset_and_removes_ringing():
    q_des = _poses(250)
    t = np.arange(len(q_des)) * DT
    static = np.array([2e-4, -1e-4, 5e-4])
    ringing = 1e-4 * np.sin(2 * np.pi * 15.0 * t)[:, None] * np.array([1.0, 1.0, 1.0])
    valid = np.ones(len(q_des), bool)
    view = sensed_errors(KIN, q_des, q_des, KIN.position(q_des) - static - ringing, valid, joints=ARM_JOINTS, dt=DT, bandwidth=5.0)
    calm = sensed_errors(KIN, q_des, q_des, KIN.position(q_des) - static, valid, joints=ARM_JOINTS, dt=DT, bandwidth=None)
    # 15 Hz through a 2nd-order 5 Hz Butterworth twice: attenuated about 80x
    assert np.max(np.abs(view.joint - calm.joint)[20:-20]) < 0.02 * np.max(np.abs(calm.joint))
