"""Hindsight Experience Replay on TorchRL's `HERReplayBuffer`, with the two fixes its use here needs.

HER 'future' (Andrychowicz et al. 2017; baselines' HER, replay_k = 4): a fraction
her_ratio = 1 - 1/(1 + k) = 0.8 of every sampled batch gets, as its desired goal, an achieved goal of
the same episode at the same or a later step, and the reward recomputed for that goal by the env's
own `compute_reward`. Pitfalls of HERReplayBuffer in TorchRL 0.14.1:
- its default `achieved_goal_key` reads the achieved goal *before* the transition, one step early;
  the goal a transition achieves is `("next", "achieved_goal")`, which `make_her_buffer` passes;
- it finds episodes in a 1-D storage from `("next", "done")` only, so a batch [B, T] from several
  envs must be flattened env by env with the last step of each env's chunk marked done
  (`episode_boundaries`), or relabelled goals of one env's chunk come from the next env's;
- once the storage is full and a write wraps round, the storage's write cursor is a tensor, and
  the buffer's episode-cache key (which holds it) can no longer be compared: every `sample()`
  raises "Boolean value of Tensor ... is ambiguous". An Env 3 run (150-step episodes) hit it at
  6667 episodes, when 1M transitions had been written. `WrapSafeHERReplayBuffer` keys the cache
  by the cursor's last index instead.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.data import HERReplayBuffer, LazyTensorStorage
from torchrl.data.replay_buffers.her import _resolve_cursor  # the cursor -> last index rule the buffer itself uses

# What a transition keeps in the replay buffer (the collector adds bookkeeping we drop).
STORED_KEYS = (
    "observation",
    "achieved_goal",
    "desired_goal",
    "action",
    ("next", "observation"),
    ("next", "achieved_goal"),
    ("next", "desired_goal"),
    ("next", "reward"),
    ("next", "done"),
    ("next", "terminated"),
)


def her_ratio(k: int) -> float:
    """Fraction of relabelled transitions for k replay goals per real goal: 1 - 1/(1 + k)."""
    return 1.0 - 1.0 / (1.0 + k)


def goal_reward_fn(compute_reward: Callable[[np.ndarray, np.ndarray], np.ndarray]):
    """A HERReplayBuffer reward_fn from a GoalEnv's `compute_reward(achieved_goal, desired_goal)`."""

    def reward_fn(td: TensorDictBase) -> torch.Tensor:
        achieved = td.get(("next", "achieved_goal")).numpy()
        desired = td.get("desired_goal").numpy()
        return torch.from_numpy(np.asarray(compute_reward(achieved, desired), dtype=np.float32)).reshape(-1, 1)

    return reward_fn


class WrapSafeHERReplayBuffer(HERReplayBuffer):
    """HERReplayBuffer whose episode cache survives the storage wrapping round (see module doc)."""

    def _storage_cache_key(self, storage) -> tuple:
        length, cursor, full = super()._storage_cache_key(storage)
        return length, _resolve_cursor(cursor), full


class NStepHERReplayBuffer(WrapSafeHERReplayBuffer):
    """HER 'future' sampling with n-step returns (`agent.n_step`): each sampled transition t, once its goal is
    relabelled, gets the discounted sum of the rewards of steps t .. t+m-1 for that goal, the next state of step
    t+m-1, and `steps_to_next_obs` = m, m = min(n, steps left in its episode). TorchRL's TD0 estimator
    discounts the bootstrap by gamma ** steps_to_next_obs (HERDDPGLoss, the reference), and
    `Agent.fused_inputs` folds gamma ** (m - 1) into the fused update's (1 - terminated) factor.
    TorchRL's HERReplayBuffer has no n-step mode, and its MultiStep transform works on collector batches,
    before the goals that HER relabels at sampling time, so the window is read here, after relabelling."""

    def __init__(self, *args, n_step: int, gamma: float, **kwargs):
        super().__init__(*args, **kwargs)
        self.n_step, self.gamma = int(n_step), float(gamma)

    def _sample(self, batch_size: int):
        data, info = super()._sample(batch_size)
        episode_ends = self._get_episode_ends(self._storage)
        if self.n_step == 1 or len(episode_ends) == 0:
            return data, info
        idx = info["index"]
        idx = torch.as_tensor(idx[0] if isinstance(idx, tuple) else idx)
        _, ep_end = self._get_episode_range(idx, episode_ends)
        ep_end = ep_end.to(idx.device)
        goal = data.get(self.goal_key)
        reward = data.get(self.reward_key).clone()
        steps = torch.ones_like(idx)
        last = idx.clone()
        # A window grows while it is inside its episode. HER's episode cache ends an episode at `done` or
        # `terminated`, so a true end (no bootstrap past it) and a time limit both close the window.
        grow = idx < ep_end
        for k in range(1, self.n_step):
            if not grow.any():
                break
            j = torch.where(grow, idx + k, last)
            step = self._storage.get(j).select(("next", "achieved_goal"))
            step.set(self.goal_key, goal)  # the sampled (maybe relabelled) goal, for every step of the window
            reward += grow.view(-1, 1) * (self.gamma ** k) * self.reward_fn(step)
            steps += grow.long()
            last = j
            grow = grow & (idx + k < ep_end)
        tail = self._storage.get(last)
        with data.unlock_():
            data.set_(self.reward_key, reward)
            for key in (("next", "observation"), ("next", "achieved_goal"), ("next", "done"), ("next", "terminated")):
                data.set_(key, tail.get(key))
            data.set("steps_to_next_obs", steps.view(-1, 1))
        return data, info


def make_her_buffer(compute_reward, capacity: int, batch_size: int, k: int = 4, n_step: int = 1,
                    gamma: float | None = None) -> HERReplayBuffer:
    """The HER 'future' buffer; with n_step > 1 (which needs gamma) its samples carry n-step returns."""
    if n_step > 1 and gamma is None:
        raise ValueError("n-step returns need the discount gamma")
    cls, extra = (NStepHERReplayBuffer, {"n_step": n_step, "gamma": gamma}) if n_step > 1 else (WrapSafeHERReplayBuffer, {})
    return cls(
        goal_reward_fn(compute_reward),
        her_ratio=her_ratio(k),
        strategy="future",
        goal_key="desired_goal",
        achieved_goal_key=("next", "achieved_goal"),  # the goal the transition reached (see module doc)
        storage=LazyTensorStorage(capacity),
        batch_size=batch_size,
        **extra,
    )


def episode_boundaries(rollout: TensorDictBase) -> TensorDictBase:
    """Flatten a collector batch [B, T] into transitions [B*T] ready for the 1-D HER buffer.

    Keeps STORED_KEYS, drops transitions with non-finite values (a diverged simulation), and marks
    `("next", "done")` at the last kept step of each env's chunk and before every dropped step, so
    that no episode HER sees spans two envs or a gap. `terminated` stays False: the critic still
    bootstraps there (time limits are truncations).
    """
    td = rollout.select(*STORED_KEYS).clone()
    B, T = td.shape
    finite = torch.ones(B, T, dtype=torch.bool)
    for key in ("observation", ("next", "observation"), ("next", "achieved_goal")):
        finite &= torch.isfinite(td.get(key)).all(-1)
    done = td.get(("next", "done")).reshape(B, T).clone()
    done[:, -1] = True
    done[:, :-1] |= ~finite[:, 1:]
    td.set(("next", "done"), done.unsqueeze(-1))
    return td[finite]
