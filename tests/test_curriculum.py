"""The plan-state curriculum: estimates from episodes, frontier draws, no starved state, resume."""

import numpy as np
import pytest

from leaper.errors import ConfigError
from leaper.learning.config import ResetConfig
from leaper.learning.curriculum import PlanStateSampler
from leaper.learning.reset import ResetDistribution

STATES = np.arange(40 * 2, dtype=float).reshape(40, 2)


def mastered_from(sampler, first, episodes=400, rng=None):
    """Feed episodes as if the policy succeeded exactly from plan states >= first."""
    rng = rng or np.random.default_rng(0)
    idx = rng.integers(0, len(sampler), size=episodes)
    sampler.record(idx, idx >= first)


def test_uniform_draws_are_the_plain_uniform_draws():
    s = PlanStateSampler(STATES, "uniform")
    a = s.sample_indices(np.random.default_rng(5), 1000)
    np.testing.assert_array_equal(a, np.random.default_rng(5).integers(0, 40, size=1000))
    mastered_from(s, 20)
    np.testing.assert_allclose(s.probabilities(), 1 / 40)  # uniform ignores the estimates, but keeps them


def test_estimates_and_frontier_follow_the_episodes():
    s = PlanStateSampler(STATES, "frontier", bandwidth=1.0)
    assert s.frontier() == 0  # an unvisited plan counts as p = 0.5 everywhere
    mastered_from(s, 25, episodes=2000)
    p = s.estimates()
    assert p[:20].max() < 0.2 and p[30:].min() > 0.8
    assert s.frontier() in range(23, 28)


def test_learned_states_count_competence_that_a_failing_segment_hides_from_the_frontier():
    """Success from states 5-19 and 30-39, failure in between: the frontier stays at the failing
    segment's end while the learned count sees both learned segments."""
    s = PlanStateSampler(STATES, "uniform", bandwidth=1.0)
    assert s.learned() == 40  # unvisited: p = 0.5 everywhere
    idx = np.random.default_rng(0).integers(0, 40, size=4000)
    s.record(idx, ((idx >= 5) & (idx < 20)) | (idx >= 30))
    assert s.frontier() in range(29, 32)
    assert s.learned() in range(23, 28)  # 25 states succeed, give or take the smoothing at the edges
    assert s.learned(threshold=1.01) == 0


def test_frontier_draws_concentrate_at_the_frontier_and_starve_nothing():
    s = PlanStateSampler(STATES, "frontier", floor=0.2, bandwidth=1.0)
    mastered_from(s, 25, episodes=2000)
    q = s.probabilities()
    assert q.sum() == pytest.approx(1.0)
    assert q.min() >= 0.2 / 40 - 1e-12  # the uniform floor
    assert q.argmax() in range(22, 28)
    assert q[22:28].sum() > 0.4  # most of the mass at the frontier (uniform would give 0.15)
    draws = s.sample_indices(np.random.default_rng(1), 20000)
    np.testing.assert_allclose(np.bincount(draws, minlength=40) / 20000, q, atol=0.01)


def test_forgetting_lets_the_estimate_follow_a_policy_that_improves():
    s = PlanStateSampler(STATES, "frontier", bandwidth=1.0, memory=200)
    mastered_from(s, 30, episodes=2000)
    before = s.frontier()
    mastered_from(s, 10, episodes=2000, rng=np.random.default_rng(1))
    assert before >= 28 and s.frontier() <= 12


def test_reset_distribution_reports_indices_and_routes_outcomes():
    cfg = ResetConfig(alpha=1.0, plan_sampling="frontier")
    dist = ResetDistribution.from_config(cfg, start=lambda rng, n: np.zeros((n, 2)), plan=STATES)
    states, labels, idx = dist.draw(np.random.default_rng(0), 50)
    np.testing.assert_array_equal(states, STATES[idx])
    sampler = dist.source("plan")
    dist.record(labels, idx, np.ones(50, dtype=bool))
    assert sampler.started.sum() == 50 and np.all(sampler.started[idx] > 0)
    mixed = ResetDistribution.from_config(ResetConfig(alpha=0.5), start=lambda rng, n: np.zeros((n, 2)), plan=STATES)
    _, labels, idx = mixed.draw(np.random.default_rng(0), 200)
    assert np.all(idx[labels == mixed.names.index("start")] == -1)


def test_state_round_trip_and_bad_config():
    s = PlanStateSampler(STATES, "frontier")
    mastered_from(s, 10)
    t = PlanStateSampler(STATES, "frontier")
    t.load_state_dict(s.state_dict())
    np.testing.assert_array_equal(t.probabilities(), s.probabilities())
    with pytest.raises(ValueError):
        PlanStateSampler(STATES[:5]).load_state_dict(s.state_dict())
    with pytest.raises(ConfigError, match="plan_sampling"):
        ResetConfig(plan_sampling="greedy").validate()
    with pytest.raises(ConfigError, match="frontier_floor"):
        ResetConfig(frontier_floor=0.0).validate()
