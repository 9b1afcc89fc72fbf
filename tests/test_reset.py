"""Reset distributions: plan resets happen with frequency alpha, sources are what they claim, and the
TorchRL env resets only the envs the collector asks for, from the mixture, keeping the task's goal."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from leaper.errors import ConfigError
from leaper.learning.config import ResetConfig
from leaper.learning.reset import ResetDistribution
from leaper.learning.torchrl_env import GoalEnvTorchRL
from tests.test_learning import PointReach

PLAN = np.array([[[0.9, 0.9]], [[0.8, 0.8]], [[0.7, 0.7]]])[:, 0]  # three distinctive "plan" states of PointReach


@pytest.mark.parametrize("alpha", [0.0, 0.3, 0.5, 1.0])
def test_plan_resets_happen_with_frequency_alpha(alpha):
    env = PointReach(1, 0)
    dist = ResetDistribution.from_config(ResetConfig(alpha=alpha).validate(), start=env.sample_start, plan=PLAN)
    states, labels = dist.sample(np.random.default_rng(1), 20000)
    from_plan = np.asarray(dist.names)[labels] == "plan"
    # 20000 Bernoulli(alpha) draws: 4 standard deviations is < 0.015.
    assert abs(from_plan.mean() - alpha) < 0.015
    # Plan draws are plan states, uniformly; start draws come from S (PointReach: [-0.15, 0.15]^2).
    if from_plan.any():
        idx = [int(np.flatnonzero(np.all(np.isclose(PLAN, s), axis=1))[0]) for s in states[from_plan]]
        assert np.allclose(np.bincount(idx, minlength=3) / len(idx), 1 / 3, atol=0.03)
    assert np.all(np.abs(states[~from_plan]) <= 0.15)


def test_cartpole_style_mixture_over_start_uniform_optimal():
    def uniform(rng, n):
        return rng.uniform(5, 6, size=(n, 2))

    def optimal(rng, n):
        return np.full((n, 2), -7.0)

    cfg = ResetConfig(alpha=0.0, uniform=0.25, optimal=0.25).validate()
    dist = ResetDistribution.from_config(cfg, start=lambda rng, n: np.zeros((n, 2)), uniform=uniform, optimal=optimal)
    assert dist.names == ["start", "uniform", "optimal"] and np.allclose(dist.weights, [0.5, 0.25, 0.25])
    states, labels = dist.sample(np.random.default_rng(0), 8000)
    names = np.asarray(dist.names)[labels]
    assert np.all(states[names == "start"] == 0) and np.all(states[names == "optimal"] == -7)
    assert np.all((states[names == "uniform"] >= 5) & (states[names == "uniform"] <= 6))
    assert abs((names == "uniform").mean() - 0.25) < 0.02


def test_bad_mixtures_fail_clearly():
    with pytest.raises(ConfigError, match="reset.alpha=0.5 needs plan states"):
        ResetDistribution.from_config(ResetConfig(alpha=0.5), start=lambda rng, n: np.zeros((n, 2)))
    with pytest.raises(ConfigError, match="sum to 1"):
        ResetDistribution({"start": lambda rng, n: np.zeros((n, 2)), "plan": PLAN}, {"start": 0.5, "plan": 0.2})
    with pytest.raises(ConfigError, match="must be <= 1"):
        ResetConfig(alpha=0.7, uniform=0.5).validate()


def test_torchrl_env_partial_reset_draws_from_the_mixture_and_keeps_the_goal():
    env = PointReach(4, 0)
    dist = ResetDistribution({"start": env.sample_start, "plan": PLAN}, {"start": 0.0, "plan": 1.0})
    tenv = GoalEnvTorchRL(env, ResetDistribution({"start": env.sample_start}, {"start": 1.0}), seed=0)
    td = tenv.reset()
    assert np.all(np.abs(td["observation"].numpy()) <= 0.15)
    tenv.reset_distribution = dist
    mask = torch.tensor([[True], [False], [True], [False]])
    before = env.get_states()
    # As the collector does: the carried data of every env plus the `_reset` mask.
    carried = td.clone().set("_reset", mask)
    out = tenv.reset(carried)
    after = env.get_states()
    assert np.array_equal(after[[1, 3]], before[[1, 3]])  # untouched envs keep their state
    assert all(any(np.allclose(after[i], p) for p in PLAN) for i in (0, 2))  # reset envs start at plan states
    assert tenv.sources[[0, 2]].tolist() == [dist.names.index("plan")] * 2
    assert np.allclose(out["desired_goal"].numpy(), env.goal)  # the desired goal stays the task's goal
    # Actions are normalised: +1 is the env's full action_high.
    step = tenv.step(out.set("action", torch.ones(4, 2)))
    assert np.allclose(out["observation"].numpy(), after)  # reset envs new, the others as carried
    moved = step["next", "observation"].numpy() - after
    assert np.allclose(moved, 0.1 * env.action_high, atol=1e-6)
