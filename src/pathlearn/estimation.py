"""Shared numerics: the recursive Kalman filter for linear parameter estimation (sect. 2.1 and
2.3 of the paper), used by identification (eq. 1), the feedforward filter (eq. 4-5) and, through
``LS_FLOOR``, the learning (eq. 2).

Parameters ``theta`` follow a random walk, each sample is one scalar measurement:

.. math:: \\theta_k = \\theta_{k-1} + w_k,\\ w_k \\sim N(0, \\mathrm{diag}(q)),\\qquad
          y_k = \\varphi_k^T \\theta_k + v_k,\\ v_k \\sim N(0, r).

With ``q = 0`` the final estimate is the regularised least-squares solution
``(P0⁻¹ + ΦᵀΦ/r)⁻¹ (P0⁻¹ θ0 + Φᵀy/r)``. Identification (eq. 1) and the feedforward filter
(eq. 4) both estimate through :func:`estimate`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["kalman_regression", "estimate", "LS_FLOOR"]

#: Smallest residual standard deviation, relative to the target's scale, that estimates assume:
#: below it the data are taken as exact (noise-free simulations) and the filter stays well posed.
LS_FLOOR = 1e-9


@njit(cache=True)
def kalman_regression(phi, y, theta0, p0, q, r):
    """Run the recursive Kalman filter over all samples; return the final estimate and covariance.

    Parameters
    ----------
    phi : (n_samples, n_params) regressors, one row per measurement
    y : (n_samples,) measurements
    theta0 : (n_params,) prior mean
    p0 : (n_params, n_params) prior covariance (symmetric positive definite)
    q : (n_params,) random-walk variance per sample of each parameter (0: constant parameters)
    r : float, measurement noise variance

    Returns
    -------
    theta : (n_params,) estimate after the last sample
    p : (n_params, n_params) its covariance

    Cost O(n_samples · n_params²); the inputs are not modified.
    """
    n, m = phi.shape
    theta = theta0.copy()
    p = p0.copy()
    ph = np.empty(m)
    for k in range(n):
        for i in range(m):
            p[i, i] += q[i]
        s = r
        pred = 0.0
        for i in range(m):
            acc = 0.0
            for j in range(m):
                acc += p[i, j] * phi[k, j]
            ph[i] = acc
            s += phi[k, i] * acc
            pred += phi[k, i] * theta[i]
        gain = (y[k] - pred) / s
        for i in range(m):
            theta[i] += ph[i] * gain
        for i in range(m):
            for j in range(m):
                p[i, j] -= ph[i] * ph[j] / s
    return theta, p


def estimate(phi: np.ndarray, y: np.ndarray, *, prior_var: np.ndarray, memory: np.ndarray) -> tuple[np.ndarray, float]:
    """Estimate ``theta`` in ``y = phi theta + v`` with the recursive Kalman filter.

    The measurement noise is not known in advance: a least-squares pass estimates it from the
    residuals (``sigma² = RSS / (n - p)``, floored at ``LS_FLOOR · rms(y)``), then the filter
    runs with ``r = sigma²``, prior ``N(0, diag(prior_var))`` and random walks whose variance
    per sample lets parameter ``i`` drift by about its own standard error over ``memory[i]``
    samples: ``q_i = sigma² / (memory_i² · mean(phi_i²))`` (0 for a regressor that is all zero).

    Parameters
    ----------
    phi : (n_samples, n_params)
    y : (n_samples,)
    prior_var : (n_params,) prior variance of each parameter
    memory : (n_params,) samples, effective memory of each parameter's random walk

    Returns
    -------
    theta : (n_params,)
    sigma : float, residual standard deviation of the least-squares fit, units of ``y``
    """
    n, m = phi.shape
    coef = np.linalg.lstsq(phi, y, rcond=None)[0]
    rss = float(np.sum((y - phi @ coef) ** 2))
    scale = float(np.sqrt(np.mean(y**2)))
    sigma = max(np.sqrt(rss / max(n - m, 1)), LS_FLOOR * (scale if scale > 0 else 1.0))
    power = np.mean(phi**2, axis=0)
    q = np.divide(sigma**2, np.asarray(memory, dtype=float) ** 2 * power, out=np.zeros(m), where=power > 0)
    theta, _ = kalman_regression(phi, y, np.zeros(m), np.diag(np.asarray(prior_var, dtype=float)), q, sigma**2)
    return theta, sigma
