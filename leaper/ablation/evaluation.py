"""One point of a learning curve: the current policy's KL to O and its success rate, from S.

The deterministic policy is rolled out from `episodes` fresh draws of the test-time start
distribution S (a batched CartPole of its own, so training envs are untouched). Those rollouts
give both numbers: the success rate (in the goal region at the last step) and an i.i.d. sample of
the policy's state-visitation distribution, one random step per rollout
(`leaper.ablation.distributions.visitation_sample`), for the k-NN KL estimate against O.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from leaper.ablation.distributions import kl_features, visitation_sample
from leaper.ablation.kl import histogram_kl_divergence, knn_kl_divergence
from leaper.envs.cartpole import CartPoleConfig, CartPoleEnv

# act(obs) -> forces [B, 1] in newtons, for an obs dict as CartPoleEnv.observe() returns it.
Policy = Callable[[dict[str, np.ndarray]], np.ndarray]


@dataclass
class KLReference:
    """The fixed side of every KL estimate (O) and the estimator's settings.

    histogram: every visited state of the policy's rollouts against every state of O, binned on a
    grid of `bins` per axis over the state bounds [low, high]. knn: one random state per rollout
    (i.i.d.) against `knn_points`, i.i.d. points of O, with distances scaled by the bounds' widths.
    """

    optimal_states: np.ndarray  # [k, 4] every state of O, in kl_features coordinates
    knn_points: np.ndarray  # [m, 4] i.i.d. points of O, in kl_features coordinates
    low: np.ndarray  # [4] state bounds
    high: np.ndarray
    estimator: str = "histogram"
    bins: int = 8
    smoothing: float = 0.01
    k: int = 1

    def divergence(self, trajectories: np.ndarray, rng: np.random.Generator) -> float:
        """KL(rho_pi || O) of the visitation distribution of trajectories [N, T+1, 4]."""
        if self.estimator == "histogram":
            states = kl_features(np.asarray(trajectories).reshape(-1, trajectories.shape[-1]))
            return histogram_kl_divergence(states, self.optimal_states, self.low, self.high, self.bins, self.smoothing)
        sample = kl_features(visitation_sample(trajectories, rng))
        return knn_kl_divergence(sample, self.knn_points, k=self.k, scale=self.high - self.low)


def rollout_policy(act: Policy, env_cfg: CartPoleConfig, rng: np.random.Generator, episodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Trajectories [episodes, T+1, 4] of `act` from S and whether each ended in the goal region [episodes]."""
    env = CartPoleEnv(env_cfg, num_envs=episodes)
    obs = env.reset(env.sample_start(rng, episodes))
    traj = [env.get_states()]
    step = None
    for _ in range(env.horizon):
        step = env.step(act(obs))
        obs = {"observation": step.obs, "achieved_goal": step.achieved_goal, "desired_goal": step.desired_goal}
        traj.append(env.get_states())
    return np.stack(traj, axis=1), np.asarray(step.success, dtype=bool)


def evaluate(act: Policy, env_cfg: CartPoleConfig, reference: KLReference, rng: np.random.Generator, episodes: int) -> dict[str, float]:
    """{kl, success_rate} of the policy `act` from `episodes` draws of S."""
    traj, success = rollout_policy(act, env_cfg, rng, episodes)
    return {"kl": reference.divergence(traj, rng), "success_rate": float(success.mean())}
