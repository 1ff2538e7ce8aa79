"""Eq. (2) solved for the command changes with the inverse Kalman filter at cost O(N n_g²).

The unknowns are the command changes ``Δu(0) .. Δu(M - 1)``, ``M = N - n_t - 1`` (later ones are
seen by no measurement within the run). Every error sample is one measurement,

.. math:: e(m) = \\sum_{i=1}^{n_g} g_i\\, \\Delta u(\\max(m - n_t - i, 0)) + v(m),\\qquad
          v(m) \\sim N(0, \\sigma_m^2),\\quad m = 0 .. N - 1,

where the ``max`` says that a run starts at rest at its first command (so ``e(0 .. n_t)`` see
``Δu(0)`` through the static gain). The prior is Gaussian, ``Δu ~ N(0, P0)`` with precision
``P0⁻¹ = (I + s D₂ᵀD₂) / p²``: independent values of standard deviation ``p`` plus a curvature
prior of strength ``s`` (samples⁴) on the second differences ``D₂``, which makes the estimate a
zero-phase smoothing spline of the model inverse whose bandwidth the data choose
(:func:`choose_prior`).

The estimate is the posterior mean, i.e. the regularised least-squares solution
``(GᵀWG + P0⁻¹) Δu = GᵀWe`` with ``W = diag(1/σ²)``. It is computed as the *inverse* (information
form) Kalman filter over a shift-register state holding the last ``n_g`` unknowns: the forward
sweep adds each measurement's information to the window and eliminates ``Δu(j)`` once it leaves
the window (that marginalisation is one row of a banded Cholesky factor, O(n_g²) operations);
the backward sweep is the Rauch-Tung-Striebel smoother in information form (back substitution).
Memory O(N n_g), cost O(N n_g²), and the same numbers as the dense solve.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.linalg import cholesky_banded

from .._validation import as_count, as_positive, as_vector, readonly
from ..errors import ShapeError
from ..estimation import LS_FLOOR

__all__ = ["inverse_kalman", "profile_evidence", "choose_prior", "PriorChoice"]

#: Search box of :func:`choose_prior`, log10 of ``(p / σ)²`` and of ``s``.
_LOG_RATIO, _LOG_SMOOTH = (-6.0, 14.0), (-2.0, 10.0)
_START, _FIRST_STEP, _LAST_STEP = (4.0, 3.0), 2.0, 0.25


@njit(cache=True, nogil=True)
def _inverse_kalman(e, weight, g, n_t, prior_precision, curvature_precision):
    """Kernel: posterior mean for P0⁻¹ = prior_precision · I + curvature_precision · D₂ᵀD₂ and
    measurement weights ``weight`` (N,) or (1,) for all samples alike.

    Returns (du (M,), log det of the posterior precision, bᵀ A⁻¹ b).
    """
    n = e.size
    uniform = weight.size == 1
    n_g = g.size
    m_unknown = n - n_t - 1
    bw = max(n_g - 1, 2)
    band = np.zeros((m_unknown, bw + 1))  # band[j, d] = A[j, j - d], then the Cholesky factor
    rhs = np.zeros(m_unknown)
    coef = np.empty(n_g)
    flipped = g[::-1].copy()  # coefficients of an unclipped window, oldest unknown first
    # forward: information of every measurement on its window of unknowns
    for m in range(n):
        lo = m - n_t - n_g  # oldest unknown seen by e(m)
        w = weight[0] if uniform else weight[m]
        if lo >= 0:
            width = n_g
            for c in range(n_g):
                coef[c] = flipped[c]
        else:  # the run starts at rest: unknowns before 0 are Δu(0)
            lo = 0
            width = max(m - n_t, 1)
            for c in range(width):
                coef[c] = 0.0
            for i in range(1, n_g + 1):
                coef[max(m - n_t - i, 0)] += g[i - 1]
        we = w * e[m]
        for c in range(width):
            row = lo + c
            wc = w * coef[c]
            rhs[row] += we * coef[c]
            for c2 in range(c + 1):
                band[row, c - c2] += wc * coef[c2]
    # prior: rows r of D₂ are (1, -2, 1) on unknowns r, r + 1, r + 2
    curv = (1.0, -2.0, 1.0)
    for j in range(m_unknown):
        band[j, 0] += prior_precision
        for a in range(3):
            r = j - a
            if 0 <= r <= m_unknown - 3:
                for b in range(a + 1):
                    band[j, a - b] += curvature_precision * curv[a] * curv[b]
    # elimination (the information filter marginalising the oldest unknown = banded Cholesky)
    inv_diag = np.empty(m_unknown)
    logdet = 0.0
    for j in range(m_unknown):
        top = min(j, bw)
        for d in range(top, 0, -1):
            k = j - d
            s = band[j, d]
            for l in range(d + 1, top + 1):
                s -= band[j, l] * band[k, l - d]
            band[j, d] = s * inv_diag[k]
        s = band[j, 0]
        for l in range(1, top + 1):
            s -= band[j, l] * band[j, l]
        root = np.sqrt(s)
        band[j, 0] = root
        inv_diag[j] = 1.0 / root
        logdet += np.log(s)
    # forward substitution in place: rhs becomes z = L⁻¹ rhs
    quad = 0.0
    for j in range(m_unknown):
        s = rhs[j]
        for l in range(1, min(j, bw) + 1):
            s -= band[j, l] * rhs[j - l]
        rhs[j] = s * inv_diag[j]
        quad += rhs[j] * rhs[j]
    # backward: the smoother (back substitution), in place: z becomes du = L⁻ᵀ z
    du = rhs
    for j in range(m_unknown - 1, -1, -1):
        s = du[j]
        for l in range(1, min(bw, m_unknown - 1 - j) + 1):
            s -= band[j + l, l] * du[j + l]
        du[j] = s * inv_diag[j]
    return du, logdet, quad


def _logdet_curvature(m: int, smoothness: float) -> float:
    """log det (I + s D₂ᵀD₂) for ``m`` unknowns, by a banded Cholesky factorisation."""
    lower = np.zeros((3, m))
    lower[0] = 1.0
    c = (1.0, -2.0, 1.0)
    for a in range(3):  # row r of D₂ adds c_a c_b at (r + a, r + b)
        for b in range(a + 1):
            lower[a - b, b : m - 2 + b] += smoothness * c[a] * c[b]
    return 2.0 * float(np.sum(np.log(cholesky_banded(lower, lower=True)[0])))


def _check_problem(e, g, n_t):
    e = as_vector("e", e, item="sample")
    g = as_vector("g", g, item="tap")
    if g.size == 0:
        raise ShapeError("g: expected at least one tap, got none")
    n_t = as_count("n_t", n_t)
    if e.size < n_t + 2:
        raise ShapeError(f"e: expected at least n_t + 2 = {n_t + 2} samples (one unknown), got {e.size}")
    return e, g, n_t


def inverse_kalman(e, g, n_t, *, noise_std, prior_std, smoothness=0.0) -> np.ndarray:
    """Command changes that best explain one joint's errors (eq. 2; see the module notes).

    Parameters
    ----------
    e : (N,) rad
        Control errors ``w - y`` of one joint at the model period.
    g : (n_g,) rad/rad
        Impulse response ``g_1 .. g_ng`` of the joint.
    n_t : int
        Dead time of the joint, samples.
    noise_std : float or (N,) rad
        Standard deviation of each error sample (a larger value trusts that sample less).
    prior_std : float, rad
        Prior standard deviation ``p`` of every ``Δu``.
    smoothness : float, samples⁴
        Strength ``s`` of the curvature prior (0: none).

    Returns
    -------
    (N - n_t - 1,) rad, ``Δu(0) .. Δu(N - n_t - 2)``; the inputs are not modified.
    """
    e, g, n_t = _check_problem(e, g, n_t)
    sigma = as_vector("noise_std", noise_std, size=1 if np.ndim(noise_std) == 0 else e.size, item="sample")
    if np.any(sigma <= 0):
        raise ValueError(f"noise_std: expected positive values, got minimum {sigma.min()}")
    prior = as_positive("prior_std", prior_std)
    smooth = as_positive("smoothness", smoothness, allow_zero=True)
    du, _, _ = _inverse_kalman(e, 1.0 / sigma**2, g, n_t, 1.0 / prior**2, smooth / prior**2)
    return du


def profile_evidence(e, g, n_t, *, ratio, smoothness) -> tuple[np.ndarray, float, float]:
    """Solve with prior ``p² = ratio · σ²`` and the noise level ``σ`` that maximises the evidence.

    For a fixed ratio the marginal likelihood ``log p(e | σ, p, s)`` is maximal at
    ``σ² = eᵀC₁⁻¹e / N`` (``C₁ = I + ratio · G S⁻¹ Gᵀ``, ``S = I + s D₂ᵀD₂``), so only
    ``ratio`` and ``smoothness`` remain to search.

    Returns
    -------
    du : (N - n_t - 1,) rad, the correction (it depends on ``ratio`` only, not on ``σ``)
    log_evidence : float, ``log p(e)`` at that ``σ`` (``-inf`` if the problem is numerically singular)
    noise_std : float, rad, that ``σ``
    """
    e, g, n_t = _check_problem(e, g, n_t)
    ratio = as_positive("ratio", ratio)
    smoothness = as_positive("smoothness", smoothness, allow_zero=True)
    return _profile(e, g, n_t, ratio, smoothness, _logdet_curvature(e.size - n_t - 1, smoothness))


def _profile(e, g, n_t, ratio, smoothness, logdet_prior):
    n = e.size
    du, logdet, quad = _inverse_kalman(e, np.ones(1), g, n_t, 1.0 / ratio, smoothness / ratio)
    scale = float(np.sqrt(np.mean(e**2)))
    var = max((float(e @ e) - quad) / n, (LS_FLOOR * (scale if scale > 0 else 1.0)) ** 2)
    logdet_c1 = logdet - (logdet_prior - du.size * np.log(ratio))
    value = -0.5 * (n * np.log(2 * np.pi * var) + n + logdet_c1)
    usable = np.isfinite(value) and np.all(np.isfinite(du))
    return du, float(value) if usable else -np.inf, float(np.sqrt(var))


@dataclass(frozen=True, eq=False)
class PriorChoice:
    """The correction of one joint with the prior of maximum evidence.

    Attributes
    ----------
    du : (M,) rad, read-only, the correction ``Δu(0) .. Δu(M - 1)``
    noise_std : float, rad, noise level the errors are explained with
    prior_std : float, rad, prior standard deviation of ``Δu``
    smoothness : float, samples⁴, strength of the curvature prior
    log_evidence : float
    """

    du: np.ndarray
    noise_std: float
    prior_std: float
    smoothness: float
    log_evidence: float

    def __post_init__(self):
        object.__setattr__(self, "du", readonly(self.du))


def choose_prior(e, g, n_t, *, start: PriorChoice | None = None) -> PriorChoice:
    """Correction with the prior (``p``, ``s``) and noise level ``σ`` of maximum evidence.

    A compass search over ``log10 (p/σ)²`` in [-6, 14] and ``log10 s`` in [-2, 10] (steps of 2
    decades halved down to a quarter), started at ``start`` (the previous iteration's choice) or
    at (4, 3); each step costs one O(N n_g²) solve, a search about 20-40. If every prior tried is
    numerically singular the correction is zero (``log_evidence = -inf``).

    Parameters
    ----------
    e, g, n_t : as :func:`inverse_kalman`
    start : PriorChoice, optional

    Returns
    -------
    PriorChoice
    """
    e, g, n_t = _check_problem(e, g, n_t)
    m = e.size - n_t - 1
    logdets: dict[float, float] = {}
    results: dict[tuple[float, float], tuple] = {}

    def evaluate(x):
        if x not in results:
            log_ratio, log_smooth = x
            if log_smooth not in logdets:
                logdets[log_smooth] = _logdet_curvature(m, 10.0**log_smooth)
            results[x] = _profile(e, g, n_t, 10.0**log_ratio, 10.0**log_smooth, logdets[log_smooth])
        return results[x][1]

    def clip(x):
        return (float(np.clip(x[0], *_LOG_RATIO)), float(np.clip(x[1], *_LOG_SMOOTH)))

    x = _START if start is None else clip((2 * np.log10(start.prior_std / start.noise_std), np.log10(max(start.smoothness, 1e-300))))
    best = evaluate(x)
    step = _FIRST_STEP
    while step >= _LAST_STEP:
        moves = [clip((x[0] + dx * step, x[1] + dy * step)) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))]
        values = [evaluate(y) for y in moves]
        k = int(np.argmax(values))
        if values[k] > best:
            x, best = moves[k], values[k]
        else:
            step /= 2
    du, value, sigma = results[x]
    if not np.isfinite(value):  # every prior tried was numerically singular: no correction
        du = np.zeros(m)
    return PriorChoice(du=du, noise_std=sigma, prior_std=sigma * 10.0 ** (x[0] / 2), smoothness=10.0 ** x[1], log_evidence=value)
