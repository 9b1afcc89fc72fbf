"""A TorchRL `EnvBase` around any batched `GoalEnv`, with partial resets drawn from a ResetDistribution.

TorchRL's collector drives it: batch_size [B], keys `observation`, `achieved_goal`, `desired_goal`,
`success`, `reset_source`, `reset_index` (and the collector's `action`, `("next", "reward")`, `done`/`terminated`/`truncated`).
The action is normalised to [-1, 1] per dimension and scaled by the env's `action_high` here, so the
exploration noise (sigma 0.2), the random actions and the action-L2 penalty act on one scale in every
dimension, as baselines' HER does with `max_u`.
Episodes end only by the horizon (or a simulator fault), which is a truncation, never a
termination: the critic keeps bootstrapping at the last step, as baselines' HER does.

When the collector resets the envs whose episode ended (`_reset` mask), each gets a new initial
state from the reset distribution (Algorithm 1's s_0 ~ xi_P w.p. alpha, else S); the source of
every env's current episode is kept in `sources` (indices into `reset_distribution.names`), and its
index within an indexed source (the plan step it started at; -1 for S) in `indices`.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.data.tensor_specs import Binary
from torchrl.envs import EnvBase

from leaper.envs.base import GoalEnv
from leaper.learning.reset import ResetDistribution


class GoalEnvTorchRL(EnvBase):
    """TorchRL view of a batched GoalEnv (numpy arrays in, tensors out, CPU)."""

    def __init__(self, env: GoalEnv, reset_distribution: ResetDistribution, seed=0):
        B = env.num_envs
        super().__init__(batch_size=torch.Size([B]), device="cpu")
        self.env = env
        self.reset_distribution = reset_distribution
        self.rng = np.random.default_rng(seed)  # reset-source draws only; the env has its own streams
        self.sources = np.zeros(B, dtype=np.int64)
        self.indices = np.full(B, -1, dtype=np.int64)
        self.action_high = np.asarray(env.action_high, dtype=np.float32)
        self.observation_spec = Composite(
            observation=Unbounded(shape=(B, env.obs_dim)),
            achieved_goal=Unbounded(shape=(B, env.goal_dim)),
            desired_goal=Unbounded(shape=(B, env.goal_dim)),
            success=Binary(n=1, shape=(B, 1), dtype=torch.bool),
            reset_source=Unbounded(shape=(B, 1), dtype=torch.int64),
            reset_index=Unbounded(shape=(B, 1), dtype=torch.int64),
            shape=(B,),
        )
        self.action_spec = Bounded(low=-1.0, high=1.0, shape=(B, env.action_dim))
        self.reward_spec = Unbounded(shape=(B, 1))
        self.full_done_spec = Composite(
            done=Binary(n=1, shape=(B, 1), dtype=torch.bool),
            terminated=Binary(n=1, shape=(B, 1), dtype=torch.bool),
            truncated=Binary(n=1, shape=(B, 1), dtype=torch.bool),
            shape=(B,),
        )

    def _obs_td(self, obs: dict[str, np.ndarray], success: np.ndarray, done: np.ndarray) -> TensorDict:
        B = self.batch_size[0]
        done_t = torch.from_numpy(np.asarray(done, dtype=bool).reshape(B, 1))
        return TensorDict(
            {
                "observation": torch.from_numpy(np.ascontiguousarray(obs["observation"], dtype=np.float32)),
                "achieved_goal": torch.from_numpy(np.ascontiguousarray(obs["achieved_goal"], dtype=np.float32)),
                "desired_goal": torch.from_numpy(np.ascontiguousarray(obs["desired_goal"], dtype=np.float32)),
                "success": torch.from_numpy(np.asarray(success, dtype=bool).reshape(B, 1)),
                "reset_source": torch.from_numpy(self.sources.reshape(B, 1).copy()),
                "reset_index": torch.from_numpy(self.indices.reshape(B, 1).copy()),
                "done": done_t,
                "terminated": torch.zeros_like(done_t),
                "truncated": done_t.clone(),
            },
            batch_size=self.batch_size,
        )

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDict:
        B = self.batch_size[0]
        mask = None if tensordict is None else tensordict.get("_reset", None)
        mask = np.ones(B, dtype=bool) if mask is None else mask.reshape(B).numpy().astype(bool)
        states, labels, indices = self.reset_distribution.draw(self.rng, int(mask.sum()))
        obs = self.env.reset(states, mask)
        self.sources[mask] = labels
        self.indices[mask] = indices
        return self._obs_td(obs, np.zeros(B, dtype=bool), np.zeros(B, dtype=bool))

    def _step(self, tensordict: TensorDictBase) -> TensorDict:
        step = self.env.step(tensordict.get("action").numpy() * self.action_high)
        out = self._obs_td(
            {"observation": step.obs, "achieved_goal": step.achieved_goal, "desired_goal": step.desired_goal},
            step.success,
            step.done,
        )
        out.set("reward", torch.from_numpy(np.asarray(step.reward, dtype=np.float32).reshape(-1, 1)))
        return out

    def _set_seed(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(seed)
