"""The goal-conditioned, batched environment interface shared by the rearrangement scenes and CartPole.

The learner, the reset distributions and evaluation see only this interface, so the same DDPG+HER
and the same reset mixture run on every environment. Arrays are numpy, batched over `num_envs`.

- `reset(states, mask)`: put the envs selected by `mask` (all when None) into the given C-states
  (one per selected env) or, when `states` is None, into draws from the start distribution S.
  Every reset starts a new episode (step counter 0, fresh randomised physics).
- `step(action)`: one control step for every env; returns a `Step`. Episodes are not auto-reset:
  the caller resets the envs whose `done` is set.
- `compute_reward(achieved_goal, desired_goal)`: the sparse reward as a pure function of goals,
  which is what HER's relabelling needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass
class Step:
    """What one batched control step returns; every field is batched over envs."""

    obs: np.ndarray  # [B, obs_dim] float32
    achieved_goal: np.ndarray  # [B, goal_dim] float32, after the step
    desired_goal: np.ndarray  # [B, goal_dim] float32
    reward: np.ndarray  # [B] float32: compute_reward(achieved_goal, desired_goal)
    done: np.ndarray  # [B] bool: the horizon is reached or the simulation faulted
    success: np.ndarray  # [B] bool: in the goal region now (counts as success at the episode's last step)
    fault: np.ndarray  # [B] bool: the simulator reported a fault (e.g. bad qacc); the episode ends, flagged


class GoalEnv(Protocol):
    num_envs: int
    obs_dim: int
    goal_dim: int
    action_dim: int
    horizon: int
    action_high: np.ndarray  # [action_dim]; actions lie in [-action_high, action_high]
    state_shape: tuple[int, ...]  # shape of one C-state accepted by reset()

    def reset(self, states: np.ndarray | None = None, mask: np.ndarray | None = None) -> dict[str, np.ndarray]: ...

    def step(self, action: np.ndarray) -> Step: ...

    def observe(self) -> dict[str, np.ndarray]: ...

    def get_states(self) -> np.ndarray: ...

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray: ...

    def sample_start(self, rng: np.random.Generator, n: int) -> np.ndarray: ...

    def close(self) -> None: ...


def sparse_reward(achieved_goal: np.ndarray, desired_goal: np.ndarray, radius: float) -> np.ndarray:
    """0 inside the goal disc, -1 outside (the paper's reward)."""
    d = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)
    return -(d > radius).astype(np.float32)
