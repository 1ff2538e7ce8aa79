import numpy as np

from pathlearn.estimation import estimate, kalman_regression


def test_recursive_estimate_equals_batch_regularised_least_squares(rng):
    n, p = 300, 6
    phi = rng.standard_normal((n, p))
    y = phi @ rng.standard_normal(p) + 0.1 * rng.standard_normal(n)
    theta0 = rng.standard_normal(p)
    a = rng.standard_normal((p, p))
    p0 = a @ a.T + 0.5 * np.eye(p)
    r = 0.01
    before = (phi.copy(), y.copy(), theta0.copy(), p0.copy())
    theta, cov = kalman_regression(phi, y, theta0, p0, np.zeros(p), r)
    info = np.linalg.inv(p0) + phi.T @ phi / r
    batch = np.linalg.solve(info, np.linalg.solve(p0, theta0) + phi.T @ y / r)
    np.testing.assert_allclose(theta, batch, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(cov, np.linalg.inv(info), rtol=1e-8, atol=1e-14)
    for x, x0 in zip((phi, y, theta0, p0), before):
        np.testing.assert_array_equal(x, x0)


def test_random_walk_tracks_a_drifting_parameter(rng):
    n = 2000
    phi = np.ones((n, 1))
    truth = np.where(np.arange(n) < n // 2, 0.0, 1.0)
    y = truth + 0.01 * rng.standard_normal(n)
    still, _ = kalman_regression(phi, y, np.zeros(1), np.eye(1), np.zeros(1), 1e-4)
    moving, _ = kalman_regression(phi, y, np.zeros(1), np.eye(1), np.full(1, 1e-4), 1e-4)
    assert abs(still[0] - 0.5) < 0.01  # constant parameter: the average
    assert abs(moving[0] - 1.0) < 0.01  # random walk: follows the recent value


def test_estimate_recovers_exact_data_and_reports_residual_level(rng):
    phi = rng.standard_normal((200, 4))
    theta = np.array([0.3, -0.2, 0.8, 0.05])
    exact, sigma = estimate(phi, phi @ theta, prior_var=np.full(4, 100.0), memory=np.full(4, 2e4))
    np.testing.assert_allclose(exact, theta, rtol=1e-8)
    assert sigma < 1e-8
    noisy, sigma = estimate(phi, phi @ theta + 0.01 * rng.standard_normal(200), prior_var=np.full(4, 100.0), memory=np.full(4, 2e4))
    assert abs(sigma - 0.01) < 0.0015 and np.max(np.abs(noisy - theta)) < 0.005
