"""The three sources of initial states of the CartPole study, and samples of a state-visitation distribution.

- S: the test-time start distribution, `CartPoleEnv.sample_start` (x_I = rest at the origin, pole
  up, plus small uniform noise).
- U: uniform over the state bounds, `CartPoleEnv.sample_uniform` (Kakade & Langford 2002).
- O: the optimal state-visitation distribution: the states visited by rollouts of the optimal policy
  pi* from S, `OptimalStates` (pi* itself comes from the shared iLQR, `leaper.ablation.optimal`).

A state-visitation distribution d_pi(s) = 1/(T+1) sum_t P(s_t = s) is sampled i.i.d. by drawing a
rollout and then a time step uniformly (`visitation_sample`). Taking every state of a rollout
instead would put consecutive, nearly equal states into one sample, and the k-NN KL estimator,
which assumes i.i.d. samples, would read those near-duplicates as a huge density.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from leaper.envs.cartpole import wrap_angle
from leaper.errors import ConfigError


def kl_features(states: np.ndarray) -> np.ndarray:
    """C-states [..., 4] as points for the KL estimate: the pole angle wrapped to [-pi, pi)."""
    s = np.array(states, dtype=np.float64)
    s[..., 2] = wrap_angle(s[..., 2])
    return s


def visitation_sample(trajectories: np.ndarray, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    """i.i.d. draws [n, d] from the visitation distribution of trajectories [N, T+1, d]: one random step per draw.

    With n = None, one step of every trajectory (n = N: each draw from its own rollout).
    """
    traj = np.asarray(trajectories)
    if traj.ndim != 3 or traj.shape[0] == 0:
        raise ConfigError(f"visitation_sample needs trajectories [N, T+1, d], got shape {traj.shape}")
    N, T1 = traj.shape[:2]
    rollout = np.arange(N) if n is None else rng.integers(0, N, size=n)
    t = rng.integers(0, T1, size=len(rollout))
    return traj[rollout, t]


@dataclass
class OptimalStates:
    """O: the trajectories [N, T+1, 4] of pi* rolled out from N draws of S, as a reset source and a KL reference."""

    trajectories: np.ndarray
    success: np.ndarray  # [N] bool: the rollout ended in the goal region

    @property
    def states(self) -> np.ndarray:
        """Every visited state [N * (T+1), 4]; drawing uniformly from them samples O."""
        return self.trajectories.reshape(-1, self.trajectories.shape[-1])

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.success))

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n reset states from O (a `ResetDistribution` sampler)."""
        states = self.states
        return states[rng.integers(0, len(states), size=n)].copy()

    def kl_points(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n i.i.d. KL-reference points from O, in `kl_features` coordinates."""
        return kl_features(visitation_sample(self.trajectories, rng, n))
