"""A run's errors as an external TCP sensor sees them, in the joint terms the learner works in.

The encoders see the motors: ``e = q_des - measured``. What they miss (gear deflection, under
gravity and in motion) is the difference ``r = FK(measured) - p_sensed`` between the TCP the
encoders predict and the one the sensor saw. It is mapped onto the joints that position the tool
by damped least squares through the Jacobian of the planned pose, and added to their encoder
errors; the other joints (the wrist, which a position alone leaves undetermined) keep their
encoder errors. The learner then corrects these errors with the same per-joint models (commands
to encoders): what it brings to zero is the sensed error.

Only what the encoders miss *below a bandwidth* is learned (a zero-phase low-pass): above it
the encoders' models do not predict the links (on the simulated r3 the elastic gears ring at
10-20 Hz, and correcting that ringing through the motors' models excites it more). Measured on
the simulated r3, Table 1's circle, an ideal sensor, 12 iterations: the true error ends at
0.019 mm with 5 Hz, 0.028 mm with 2 Hz, 0.034 mm with 10 Hz and 0.10 mm without the low-pass.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, sosfiltfilt
from scipy.spatial.transform import Rotation

__all__ = ["SensedErrors", "sensed_errors", "ARM_JOINTS"]

#: The joints a position-only sensor's error is mapped onto: the arm, which places the wrist.
ARM_JOINTS = (0, 1, 2)
#: Damping of the least-squares map, relative to the mean squared Jacobian column (rad² per m²
#: equivalent): keeps the map bounded near singular poses, negligible elsewhere.
_DAMPING = 1e-6


@dataclass(frozen=True, eq=False)
class SensedErrors:
    """The errors of one run from a sensor's positions at its rows.

    Attributes
    ----------
    joint : (N, n_joints) rad, the encoder errors with the sensed TCP error mapped onto ``joints``
    position : (N, 3) m, the sensed TCP at every row; rows the sensor missed are the encoders'
        TCP moved by the sensed-minus-encoder difference interpolated from the rows around
    noise_gain : (n_joints,) rad per m, how much of the sensor's per-row position noise (per
        axis) reaches each joint's error (rms over the rows; 0 for joints not mapped onto)
    """

    joint: np.ndarray
    position: np.ndarray
    noise_gain: np.ndarray


def _filled(values: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """``values`` (N, c) with the rows where ``valid`` is False interpolated linearly over the row
    index from the valid rows around them (held beyond the first and last)."""
    rows = np.arange(values.shape[0])
    return np.stack([np.interp(rows, rows[valid], values[valid, c]) for c in range(values.shape[1])], axis=1)


def _low_pass(values: np.ndarray, bandwidth: float, dt: float) -> np.ndarray:
    """``values`` (N, c) through a zero-phase 2nd-order Butterworth low-pass of ``bandwidth`` Hz,
    about their first row (the run starts at rest)."""
    sos = butter(2, bandwidth, fs=1.0 / dt, output="sos")
    return sosfiltfilt(sos, values - values[0], axis=0, padlen=min(values.shape[0] - 1, 3 * (2 * sos.shape[0] + 1))) + values[0]


def sensed_errors(
    kinematics,
    q_des: np.ndarray,
    measured: np.ndarray,
    position: np.ndarray,
    valid: np.ndarray,
    *,
    joints,
    dt: float,
    bandwidth: float | None,
    orientation=None,
) -> SensedErrors:
    """The learner's errors of a run whose TCP a sensor saw at the run's rows.

    Parameters
    ----------
    kinematics : Kinematics
    q_des, measured : (N, n_joints) rad, the desired path and the encoders
    position : (N, 3) m, the sensed TCP at the rows (only the ``valid`` rows are read)
    valid : (N,) bool, at least one True
    joints : sequence of int, the joints the sensed error is mapped onto
    dt : s, the rows' period
    bandwidth : Hz or None, what the encoders miss is low-passed to it (None: as sensed)
    orientation : (N, 4) unit quaternions ``w, x, y, z``, optional: the sensed tool orientation;
        the rotation error is then mapped too (``joints`` should be all six)
    """
    joints = list(joints)
    p_enc = kinematics.position(measured)
    miss = p_enc - np.where(valid[:, None], position, p_enc)  # 0 where the sensor missed (filled below)
    if orientation is not None:
        _, R_enc = kinematics.forward(measured)
        quat = np.where(valid[:, None], orientation, [1.0, 0.0, 0.0, 0.0])
        sensed = Rotation.from_quat(quat[:, [1, 2, 3, 0]])  # scipy: x, y, z, w
        # -ω, ω the rotation from the encoders' tool frame to the sensed one (world axes)
        turn = -(sensed * Rotation.from_matrix(R_enc).inv()).as_rotvec()
        miss = np.concatenate([miss, np.where(valid[:, None], turn, 0.0)], axis=1)
    miss = _filled(miss, valid)
    if bandwidth is not None:
        miss = _low_pass(miss, bandwidth, dt)
    J = kinematics.jacobian(q_des)[:, : miss.shape[1], joints]  # (N, 3 or 6, m)
    JtJ = np.einsum("nki,nkj->nij", J, J)
    damping = _DAMPING * np.mean(np.trace(JtJ, axis1=1, axis2=2)) / len(joints)
    A = np.linalg.solve(JtJ + damping * np.eye(len(joints)), np.swapaxes(J, 1, 2))  # (N, m, 3 or 6)
    error = np.asarray(q_des, dtype=np.float64) - measured
    error[:, joints] += np.einsum("nik,nk->ni", A, miss)
    gain = np.zeros(error.shape[1])
    gain[joints] = np.sqrt(np.mean(np.sum(A[:, :, :3] ** 2, axis=2), axis=0))
    return SensedErrors(joint=error, position=p_enc - miss[:, :3], noise_gain=gain)
