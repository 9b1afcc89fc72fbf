"""KL divergence between a policy's state-visitation distribution and the optimal one O, from samples.

The paper plots "the KL divergence between the resulting policy's state distribution and the
optimal state distribution" without naming an estimator. Both distributions are known only
through samples (states visited in rollouts) in a continuous 4-d state space. Two estimators:

`histogram_kl_divergence` (the study's default): both samples binned on one grid over the state
bounds (plus an open overflow bin at each end of every axis, which is where a fallen pole's states
land), KL of the binned distributions, with additive (Dirichlet) smoothing of O's counts so that a
bin O never visits costs a large but finite log-ratio. It measures the divergence at the grid's
resolution. That is what the study needs: O, the visitation of a feedback policy from a small S,
is a thin tube around pi*'s nominal trajectory, and any density-based estimate of KL to a thin
tube reads a policy that runs 1 cm beside it as almost disjoint (a nearly infinite KL), so it
cannot rank policies; at a resolution of ~1/8 of the state bounds, "near the optimal states"
counts as near. Binned KL never exceeds the continuous KL (data processing inequality) and
converges to it as bins shrink and samples grow.

`knn_kl_divergence`: the k-nearest-neighbour estimator of Wang, Kulkarni & Verdu (2009, IEEE
Trans. Inf. Theory 55(5), "Divergence estimation for multidimensional densities via
k-nearest-neighbor distances"), for distributions with densities (`ablate.kl_estimator=knn`):

    D(P || Q) ~= d/n * sum_i log(nu_k(i) / rho_k(i)) + log(m / (n - 1))

with x_1..x_n ~ P, y_1..y_m ~ Q in R^d, rho_k(i) the distance from x_i to its k-th nearest
neighbour among the other x's and nu_k(i) the distance to its k-th nearest neighbour among the
y's. It is consistent (asymptotically unbiased, mean-square consistent) for any k, needs no
binning (a histogram over 4-d states would have mostly empty bins at these sample sizes) and no
smoothing parameter besides k. The direction is D(rho_pi || O): states the policy visits where
O has none (a fallen pole, a cart that overshoots) make it large; a policy whose visitation
matches O's drives it to ~0. It can come out slightly negative from sampling noise.

Distances are Euclidean after dividing every coordinate by `scale` (the state bounds' widths in
the study): KL is invariant to that rescaling, but the k-NN estimate at finite n is not, and
metres, radians and their rates are not commensurate.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from leaper.errors import ConfigError

# Exact duplicates make a k-NN distance 0 and the log infinite; the estimator assumes densities,
# so ties (e.g. two rollouts from one start) are broken by flooring distances at this fraction of
# the samples' spread. Continuous-state rollouts from random starts never hit it in practice.
_TIE_FLOOR = 1e-9


def knn_kl_divergence(p: np.ndarray, q: np.ndarray, k: int = 5, scale: np.ndarray | None = None) -> float:
    """Wang-Kulkarni-Verdu k-NN estimate of D(P || Q) in nats from samples p [n, d] ~ P and q [m, d] ~ Q."""
    p = np.asarray(p, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    if p.ndim != 2 or q.ndim != 2 or p.shape[1] != q.shape[1]:
        raise ConfigError(f"KL estimate needs samples [n, d] and [m, d] of one dimension, got {p.shape} and {q.shape}")
    n, d = p.shape
    m = len(q)
    if k < 1 or n <= k or m < k:
        raise ConfigError(f"KL estimate with k={k} needs more than k samples of P (got {n}) and at least k of Q (got {m})")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        raise ConfigError("KL estimate: samples must be finite")
    if scale is not None:
        scale = np.asarray(scale, dtype=np.float64)
        p, q = p / scale, q / scale
    floor = _TIE_FLOOR * max(float(np.ptp(np.vstack([p, q]), axis=0).max()), 1.0)
    # k+1 neighbours within P: the first is the point itself (distance 0).
    rho = cKDTree(p).query(p, k=k + 1)[0][:, k]
    nu = cKDTree(q).query(p, k=k)[0]
    nu = nu if k == 1 else nu[:, k - 1]
    rho, nu = np.maximum(rho, floor), np.maximum(nu, floor)
    return float(d / n * np.sum(np.log(nu / rho)) + np.log(m / (n - 1)))


def histogram_kl_divergence(p: np.ndarray, q: np.ndarray, low: np.ndarray, high: np.ndarray, bins: int = 8,
                            smoothing: float = 0.01) -> float:
    """Binned estimate of D(P || Q) in nats from samples p [n, d] ~ P and q [m, d] ~ Q.

    Every axis gets `bins` equal bins over [low, high] plus one overflow bin below and one above.
    P's histogram is its empirical frequencies; Q's gets `smoothing` pseudo-counts in every bin
    (q_b = (count_b + smoothing) / (m + smoothing * B), B = (bins + 2)^d), so the estimate is
    finite when P visits bins Q does not. Samples need not be i.i.d. (counts only).
    """
    p = np.asarray(p, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    if p.ndim != 2 or q.ndim != 2 or p.shape[1] != q.shape[1] or len(p) == 0 or len(q) == 0:
        raise ConfigError(f"KL estimate needs non-empty samples [n, d] and [m, d] of one dimension, got {p.shape} and {q.shape}")
    if bins < 1 or not smoothing > 0:
        raise ConfigError(f"histogram KL needs bins >= 1 and smoothing > 0, got bins={bins}, smoothing={smoothing}")
    low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    d = p.shape[1]
    n_cells = float(bins + 2) ** d

    def cells(x: np.ndarray) -> np.ndarray:
        # Bin 0 = below low, 1..bins inside, bins+1 = above high; NaN (a faulted state) lands above.
        pos = np.nan_to_num((x - low) / (high - low) * bins, nan=bins, posinf=bins, neginf=-1.0)
        idx = np.clip(np.floor(pos).astype(np.int64) + 1, 0, bins + 1)
        return np.ravel_multi_index(idx.T, (bins + 2,) * d)

    p_cells, p_counts = np.unique(cells(p), return_counts=True)
    q_cells, q_counts = np.unique(cells(q), return_counts=True)
    q_at_p = np.zeros(len(p_cells))
    pos = np.searchsorted(q_cells, p_cells)
    hit = (pos < len(q_cells)) & (q_cells[np.minimum(pos, len(q_cells) - 1)] == p_cells)
    q_at_p[hit] = q_counts[pos[hit]]
    p_prob = p_counts / len(p)
    q_prob = (q_at_p + smoothing) / (len(q) + smoothing * n_cells)
    return float(np.sum(p_prob * np.log(p_prob / q_prob)))


def gaussian_kl(mu_p: np.ndarray, cov_p: np.ndarray, mu_q: np.ndarray, cov_q: np.ndarray) -> float:
    """Closed-form D(N(mu_p, cov_p) || N(mu_q, cov_q)) in nats (the estimator's test reference)."""
    mu_p, mu_q = np.asarray(mu_p, float), np.asarray(mu_q, float)
    cov_p, cov_q = np.asarray(cov_p, float), np.asarray(cov_q, float)
    d = len(mu_p)
    inv_q = np.linalg.inv(cov_q)
    diff = mu_q - mu_p
    _, logdet_p = np.linalg.slogdet(cov_p)
    _, logdet_q = np.linalg.slogdet(cov_q)
    return float(0.5 * (np.trace(inv_q @ cov_p) + diff @ inv_q @ diff - d + logdet_q - logdet_p))
