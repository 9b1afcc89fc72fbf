"""The k-NN KL estimator against closed-form KL divergences of Gaussians."""

import numpy as np
import pytest

from leaper.ablation.kl import gaussian_kl, histogram_kl_divergence, knn_kl_divergence
from leaper.errors import ConfigError


def test_gaussian_closed_form_matches_known_values():
    d = 4
    assert gaussian_kl(np.zeros(d), np.eye(d), np.zeros(d), np.eye(d)) == pytest.approx(0.0, abs=1e-12)
    # A unit mean shift under identity covariance: |mu|^2 / 2.
    assert gaussian_kl(np.array([1.0, 0, 0, 0]), np.eye(d), np.zeros(d), np.eye(d)) == pytest.approx(0.5)
    # Isotropic scale s: d/2 (s^2 - 1 - 2 ln s).
    s = 0.3
    assert gaussian_kl(np.zeros(d), s**2 * np.eye(d), np.zeros(d), np.eye(d)) == pytest.approx(d / 2 * (s**2 - 1 - 2 * np.log(s)))


@pytest.mark.parametrize(
    "mu_p, cov_p, tol",
    [
        (np.array([1.0, 0.0, 0.0, 0.0]), np.eye(4), 0.1),  # a shift: KL 0.5
        # A larger shift puts P in Q's tails, where Q's samples are sparse: the estimate is known to
        # be low at finite n (here ~1.45 at n = 4000; it converges as n grows).
        (np.array([1.5, -1.0, 0.5, 0.0]), np.eye(4), 0.35),  # KL 1.75
        (np.zeros(4), 0.3**2 * np.eye(4), 0.2),  # P narrow inside Q: KL 3.0
        (np.array([0.5, 0.0, 0.0, 0.0]), np.diag([0.5, 0.5, 1.0, 1.0]) ** 2, 0.15),  # shift and squeeze: KL 0.84
    ],
)
def test_knn_estimate_is_close_to_the_closed_form(mu_p, cov_p, tol):
    rng = np.random.default_rng(0)
    mu_q, cov_q = np.zeros(4), np.eye(4)
    true = gaussian_kl(mu_p, cov_p, mu_q, cov_q)
    est = np.mean([
        knn_kl_divergence(rng.multivariate_normal(mu_p, cov_p, 4000), rng.multivariate_normal(mu_q, cov_q, 4000))
        for _ in range(3)
    ])
    assert est == pytest.approx(true, abs=tol)


def test_same_distribution_gives_about_zero_and_estimates_order_like_the_truth():
    rng = np.random.default_rng(1)
    q = rng.normal(size=(3000, 4))
    assert abs(knn_kl_divergence(rng.normal(size=(3000, 4)), q)) < 0.05
    shifts = [0.25, 0.75, 1.5, 3.0]
    est = [knn_kl_divergence(rng.normal(size=(2000, 4)) + [s, 0, 0, 0], q) for s in shifts]
    assert all(a < b for a, b in zip(est, est[1:]))  # monotone in the true KL s^2 / 2


def test_scale_makes_the_estimate_unit_free():
    # KL is invariant to rescaling a coordinate; with `scale` the estimator sees the same points.
    rng = np.random.default_rng(2)
    p, q = rng.normal(size=(1500, 4)) + [0.5, 0, 0, 0], rng.normal(size=(1500, 4))
    stretch = np.array([100.0, 1.0, 0.01, 1.0])
    assert knn_kl_divergence(p * stretch, q * stretch, scale=stretch) == pytest.approx(knn_kl_divergence(p, q), abs=1e-9)


def test_duplicates_do_not_give_infinity_and_bad_input_is_refused():
    rng = np.random.default_rng(3)
    p = np.repeat(rng.normal(size=(500, 4)), 2, axis=0)  # every point twice: rho = 0 without the floor
    assert np.isfinite(knn_kl_divergence(p, rng.normal(size=(1000, 4))))
    with pytest.raises(ConfigError):
        knn_kl_divergence(np.zeros((10, 3)), np.zeros((10, 4)))
    with pytest.raises(ConfigError):
        knn_kl_divergence(np.zeros((3, 4)), np.zeros((10, 4)), k=5)


@pytest.mark.parametrize(
    "d, mu, sigma, bins, n, tol",
    [
        (1, 1.0, 1.0, 32, 100_000, 0.03),  # shift: KL 0.5
        (1, 0.0, 0.5, 32, 100_000, 0.03),  # squeeze: KL 0.318
        (4, 1.0, 1.0, 8, 400_000, 0.05),  # the study's dimension and bins, 8 bins over +-4 sigma
        (4, 1.0, 0.7, 8, 400_000, 0.08),  # shift and squeeze: KL 0.60
    ],
)
def test_histogram_estimate_approaches_the_closed_form(d, mu, sigma, bins, n, tol):
    rng = np.random.default_rng(4)
    mu_p, cov_p = np.zeros(d), np.eye(d)
    mu_p[0], cov_p[0, 0] = mu, sigma**2
    true = gaussian_kl(mu_p, cov_p, np.zeros(d), np.eye(d))
    p, q = rng.multivariate_normal(mu_p, cov_p, n), rng.multivariate_normal(np.zeros(d), np.eye(d), n)
    est = histogram_kl_divergence(p, q, -4 * np.ones(d), 4 * np.ones(d), bins=bins, smoothing=0.01)
    assert est == pytest.approx(true, abs=tol)
    assert est <= true + 0.02  # binning only loses information (data processing inequality), up to sampling noise


def test_histogram_estimate_of_discrete_distributions_is_their_kl():
    rng = np.random.default_rng(5)
    centres = np.array([0.5, 1.5, 2.5, 3.5])  # the bin centres of 4 bins over [0, 4]
    p_prob, q_prob = np.array([0.1, 0.2, 0.3, 0.4]), np.array([0.4, 0.3, 0.2, 0.1])
    p = rng.choice(centres, size=200_000, p=p_prob)[:, None]
    q = rng.choice(centres, size=200_000, p=q_prob)[:, None]
    est = histogram_kl_divergence(p, q, [0.0], [4.0], bins=4, smoothing=1e-6)
    assert est == pytest.approx(float(np.sum(p_prob * np.log(p_prob / q_prob))), abs=0.01)


def test_histogram_overflow_bins_catch_states_beyond_the_bounds():
    rng = np.random.default_rng(6)
    q = rng.uniform(-1, 1, size=(5000, 2))
    inside = histogram_kl_divergence(rng.uniform(-1, 1, size=(5000, 2)), q, [-1, -1], [1, 1], bins=4)
    fallen = histogram_kl_divergence(rng.uniform(3, 5, size=(5000, 2)), q, [-1, -1], [1, 1], bins=4)
    assert inside < 0.01
    # All of P in a bin Q never visits: log of 1 / (smoothed q) = log((5000 + 0.01 * 36) / 0.01).
    assert fallen == pytest.approx(np.log((5000 + 0.01 * 36) / 0.01), rel=1e-9)
    assert np.isfinite(histogram_kl_divergence(np.full((3, 2), np.nan), q, [-1, -1], [1, 1]))
