"""The Jacobian check both kinematics builders' tests share: columns against central differences."""

from __future__ import annotations

import numpy as np


def angular_from_rotations(R_plus, R_minus, h):
    """The angular velocity (3,) rad/unit that turns ``R_minus`` into ``R_plus`` over ``2 h``."""
    W = (R_plus - R_minus) / (2 * h) @ ((R_plus + R_minus) / 2).T
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def assert_jacobian_is_central_differences(kin, q, h=1e-6, atol=1e-8):
    """``kin.jacobian(q)`` (6, 6): rows 0-2 the TCP's linear, 3-5 its angular velocity per joint
    speed, equal to central differences of ``kin.forward`` to ``atol``."""
    J = kin.jacobian(q)
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = h
        (p1, R1), (p0, R0) = kin.forward(q + dq), kin.forward(q - dq)
        np.testing.assert_allclose(J[:3, i], (p1 - p0) / (2 * h), rtol=0, atol=atol)
        np.testing.assert_allclose(J[3:, i], angular_from_rotations(R1, R0, h), rtol=0, atol=atol)
