import numpy as np
import pytest
from scipy.stats import multivariate_normal

import pathlearn as pl
from pathlearn.learning import choose_prior, inverse_kalman, profile_evidence


def _dense_g(n, g, n_t):
    """Eq. (2) as a dense matrix, the run starting at rest (unknowns before 0 are Δu(0))."""
    m = n - n_t - 1
    G = np.zeros((n, m))
    for row in range(n):
        for i, gi in enumerate(g, start=1):
            G[row, max(row - n_t - i, 0)] += gi
    return G


def _curvature(m):
    d2 = np.diff(np.eye(m), n=2, axis=0)
    return d2.T @ d2


@pytest.mark.parametrize("n, n_g, n_t, smoothness", [(4, 2, 1, 3.0), (60, 1, 0, 5.0), (300, 7, 3, 0.0), (1000, 12, 5, 40.0), (2000, 7, 3, 3.0)])
def test_equals_the_dense_regularised_solution(n, n_g, n_t, smoothness, rng):
    g = rng.uniform(0.0, 0.4, n_g)
    e = rng.standard_normal(n)
    sigma = rng.uniform(0.5, 2.0, n)
    e0, g0 = e.copy(), g.copy()
    du = inverse_kalman(e, g, n_t, noise_std=sigma, prior_std=0.7, smoothness=smoothness)
    G = _dense_g(n, g, n_t)
    W = np.diag(1 / sigma**2)
    P_inv = (np.eye(n - n_t - 1) + smoothness * _curvature(n - n_t - 1)) / 0.7**2
    dense = np.linalg.solve(G.T @ W @ G + P_inv, G.T @ W @ e)
    assert du.shape == (n - n_t - 1,)
    np.testing.assert_allclose(du, dense, rtol=1e-9, atol=1e-9 * np.max(np.abs(dense)))
    np.testing.assert_array_equal(e, e0)
    np.testing.assert_array_equal(g, g0)


def test_inverts_exact_errors():
    g = np.array([0.4, 0.3, 0.2, 0.1])  # minimum phase: the exact inverse is well posed
    n, n_t = 200, 2
    du_true = 1e-3 * np.sin(np.arange(n - n_t - 1) / 9.0)
    e = _dense_g(n, g, n_t) @ du_true
    du = inverse_kalman(e, g, n_t, noise_std=1e-9, prior_std=1.0)
    np.testing.assert_allclose(du, du_true, atol=1e-12)


def test_profile_evidence_is_the_marginal_likelihood_at_its_best_noise_level(rng):
    n, n_t, g = 80, 2, np.array([0.3, 0.5, 0.2])
    e = np.cumsum(rng.standard_normal(n)) * 1e-3
    ratio, smoothness = 50.0, 20.0
    du, value, sigma = profile_evidence(e, g, n_t, ratio=ratio, smoothness=smoothness)
    G = _dense_g(n, g, n_t)
    S_inv = np.linalg.inv(np.eye(n - n_t - 1) + smoothness * _curvature(n - n_t - 1))

    def logpdf(s):
        return multivariate_normal(np.zeros(n), s**2 * (np.eye(n) + ratio * G @ S_inv @ G.T)).logpdf(e)

    assert value == pytest.approx(logpdf(sigma), rel=1e-10)
    assert logpdf(0.98 * sigma) < value > logpdf(1.02 * sigma)
    np.testing.assert_allclose(du, inverse_kalman(e, g, n_t, noise_std=sigma, prior_std=sigma * np.sqrt(ratio), smoothness=smoothness), rtol=1e-9)


def test_choose_prior_finds_a_local_maximum_of_the_evidence(rng):
    n, n_t, g = 400, 3, np.array([0.05, 0.2, 0.4, 0.25, 0.1])
    du_true = 2e-3 * np.sin(np.arange(n - n_t - 1) / 20.0)
    e = _dense_g(n, g, n_t) @ du_true + 1e-5 * rng.standard_normal(n)
    choice = choose_prior(e, g, n_t)
    assert choice.noise_std == pytest.approx(1e-5, rel=0.15)
    assert np.sqrt(np.mean((choice.du - du_true) ** 2)) < 0.02 * np.sqrt(np.mean(du_true**2))
    log_ratio, log_smooth = 2 * np.log10(choice.prior_std / choice.noise_std), np.log10(choice.smoothness)
    for dr, ds in ((0.25, 0), (-0.25, 0), (0, 0.25), (0, -0.25)):
        other = profile_evidence(e, g, n_t, ratio=10 ** (log_ratio + dr), smoothness=10 ** (log_smooth + ds))[1]
        assert other <= choice.log_evidence + 1e-9
    assert not choice.du.flags.writeable
    again = choose_prior(e, g, n_t, start=choice)  # a warm start at the optimum stays there
    assert again.log_evidence == pytest.approx(choice.log_evidence)


def test_noise_only_errors_give_almost_no_correction(rng):
    g = np.array([0.2, 0.5, 0.3])
    e = 2e-5 * rng.standard_normal(500)
    choice = choose_prior(e, g, 2)
    assert np.max(np.abs(choice.du)) < 0.2 * 2e-5


@pytest.mark.parametrize(
    "args, kwargs, error, match",
    [
        ((np.zeros(3), [0.5], 2), {}, pl.ShapeError, "e: expected at least n_t \\+ 2 = 4 samples"),
        ((np.zeros((3, 2)), [0.5], 0), {}, pl.ShapeError, "e: expected a 1-D array"),
        ((np.zeros(10), [], 0), {}, pl.ShapeError, "g: expected at least one tap"),
        ((np.full(10, np.nan), [0.5], 0), {}, pl.NonFiniteError, "e: sample 0"),
        ((np.zeros(10), [0.5], -1), {}, ValueError, "n_t: expected an integer >= 0"),
        ((np.zeros(10), [0.5], 0), {"noise_std": 0.0}, ValueError, "noise_std: expected positive values"),
        ((np.zeros(10), [0.5], 0), {"noise_std": np.ones(9)}, pl.ShapeError, "noise_std: expected 10 values"),
        ((np.zeros(10), [0.5], 0), {"prior_std": -1.0}, ValueError, "prior_std"),
        ((np.zeros(10), [0.5], 0), {"smoothness": -1.0}, ValueError, "smoothness"),
    ],
)
def test_bad_input(args, kwargs, error, match):
    with pytest.raises(error, match=match):
        inverse_kalman(*args, **{"noise_std": 1.0, "prior_std": 1.0, **kwargs})
