"""HER relabelling through TorchRL's HERReplayBuffer and our two fixes (achieved-goal key, env chunk ends).

Transitions are tagged: observation = (env, step) and the achieved goal after step t of env e is
(10 e + t + 1, 0), unique, so every relabelled goal can be traced to the transition it came from.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict

from leaper.envs.base import sparse_reward
from leaper.learning.her import episode_boundaries, her_ratio, make_her_buffer

B, T, RADIUS = 3, 6, 0.5
GOAL = torch.tensor([100.0, 0.0])


def tagged_rollout() -> TensorDict:
    """A collector-shaped batch [B, T]: one episode per env, none marked done (all time-limited later)."""
    e = torch.arange(B).view(B, 1).expand(B, T).float()
    t = torch.arange(T).view(1, T).expand(B, T).float()
    ag = torch.stack([10 * e + t, torch.zeros(B, T)], -1)
    ag_next = torch.stack([10 * e + t + 1, torch.zeros(B, T)], -1)
    goal = GOAL.expand(B, T, 2)
    done = torch.zeros(B, T, 1, dtype=torch.bool)
    return TensorDict({
        "observation": torch.stack([e, t], -1), "achieved_goal": ag, "desired_goal": goal, "action": torch.zeros(B, T, 2),
        "next": {"observation": torch.stack([e, t + 1], -1), "achieved_goal": ag_next, "desired_goal": goal,
                 "reward": -torch.ones(B, T, 1), "done": done, "terminated": done.clone()},
        "collector": {"traj_ids": torch.zeros(B, T, dtype=torch.long)},
    }, batch_size=[B, T])


def reward(ag, g):
    return sparse_reward(ag, g, RADIUS)


def sample_all(n=4000):
    buf = make_her_buffer(reward, capacity=1000, batch_size=n, k=4)
    buf.extend(episode_boundaries(tagged_rollout()))
    return buf.sample()


def test_her_ratio_of_four_replay_goals_is_0_8():
    assert her_ratio(4) == 0.8
    batch = sample_all()
    relabelled = ~torch.all(batch["desired_goal"] == GOAL, dim=-1)
    assert abs(relabelled.float().mean().item() - 0.8) < 0.01


def test_relabelled_goals_come_from_the_same_episode_at_the_same_or_a_later_step():
    batch = sample_all()
    env, step = batch["observation"].unbind(-1)
    goal = batch["desired_goal"]
    relabelled = ~torch.all(goal == GOAL, dim=-1)
    goal_env = torch.div(goal[relabelled, 0] - 1, 10, rounding_mode="floor")
    goal_step = goal[relabelled, 0] - 1 - 10 * goal_env  # the transition whose next achieved goal it is
    assert torch.equal(goal_env, env[relabelled])  # never another env's episode
    assert torch.all(goal_step >= step[relabelled]) and torch.all(goal_step <= T - 1)
    # 'future' covers the whole rest of the episode, including the transition's own outcome
    assert goal_step.eq(step[relabelled]).any() and (goal_step - step[relabelled]).max() == T - 1
    assert torch.equal(batch["next", "desired_goal"], goal)  # the next state sees the same goal


def test_relabelled_rewards_are_the_reward_of_the_relabelled_goal():
    batch = sample_all()
    expected = reward(batch["next", "achieved_goal"].numpy(), batch["desired_goal"].numpy())
    assert np.array_equal(batch["next", "reward"].squeeze(-1).numpy(), expected)
    relabelled = ~torch.all(batch["desired_goal"] == GOAL, dim=-1)
    # a goal relabelled with the transition's own outcome is reached: reward 0; the real goal never is
    assert (batch["next", "reward"][relabelled] == 0).any()
    assert torch.all(batch["next", "reward"][~relabelled] == -1)


def test_without_chunk_ends_goals_would_cross_envs():
    """The pitfall the fix is for: a [B, T] batch flattened as is makes one long 'episode'."""
    buf = make_her_buffer(reward, capacity=1000, batch_size=4000, k=4)
    raw = tagged_rollout().select(*[k for k in tagged_rollout().keys(True, True) if k[0] != "collector"]).reshape(-1)
    buf.extend(raw)
    batch = buf.sample()
    goal = batch["desired_goal"]
    relabelled = ~torch.all(goal == GOAL, dim=-1)
    goal_env = torch.div(goal[relabelled, 0] - 1, 10, rounding_mode="floor")
    assert (goal_env != batch["observation"][relabelled, 0]).any()


def test_episode_boundaries_keeps_termination_false_and_drops_diverged_steps():
    rollout = tagged_rollout()
    rollout["next", "observation"][1, 3] = float("nan")
    flat = episode_boundaries(rollout)
    assert flat.shape == (B * T - 1,)
    assert not flat["next", "terminated"].any()
    done_at = flat["observation"][flat["next", "done"].squeeze(-1)].tolist()
    assert sorted(map(tuple, done_at)) == [(0.0, 5.0), (1.0, 2.0), (1.0, 5.0), (2.0, 5.0)]


def test_a_full_buffer_that_wraps_round_still_samples_goals_of_the_same_episode():
    """The storage wraps once capacity is reached (Env 3 does at 6667 episodes of 150 steps); TorchRL's
    HERReplayBuffer then fails on every sample but the first (her.py), ours keeps relabelling within episodes."""
    import pytest
    from torchrl.data import HERReplayBuffer, LazyTensorStorage

    def fill(buf):
        for _ in range(3):  # 3 x 18 transitions into 40 slots: the third write wraps round
            buf.extend(episode_boundaries(tagged_rollout()))
        return buf

    buf = fill(make_her_buffer(reward, capacity=40, batch_size=2000, k=4))
    assert len(buf) == 40 and buf._storage._is_full
    for _ in range(3):  # as in training: sample, write again (wrapping), sample; the cache key is compared each time
        batch = buf.sample()
        buf.extend(episode_boundaries(tagged_rollout()))
    batch = buf.sample()
    env, step = batch["observation"].unbind(-1)
    goal = batch["desired_goal"]
    relabelled = ~torch.all(goal == GOAL, dim=-1)
    assert relabelled.float().mean().item() > 0.7
    goal_env = torch.div(goal[relabelled, 0] - 1, 10, rounding_mode="floor")
    goal_step = goal[relabelled, 0] - 1 - 10 * goal_env
    assert torch.equal(goal_env, env[relabelled]) and torch.all(goal_step >= step[relabelled])
    expected = reward(batch["next", "achieved_goal"].numpy(), goal.numpy())
    assert np.array_equal(batch["next", "reward"].squeeze(-1).numpy(), expected)
    # TorchRL's own buffer fails the same way: when this stops failing, the subclass can go
    plain = fill(HERReplayBuffer(buf.reward_fn, her_ratio=0.8,
                                 strategy="future", goal_key="desired_goal", achieved_goal_key=("next", "achieved_goal"),
                                 storage=LazyTensorStorage(40), batch_size=2000))
    plain.sample()
    plain.extend(episode_boundaries(tagged_rollout()))
    with pytest.raises(RuntimeError, match="ambiguous"):
        plain.sample()


def test_n_step_returns_sum_the_relabelled_goal_s_rewards_up_to_the_episode_s_end():
    gamma, n = 0.9, 3
    buf = make_her_buffer(reward, capacity=1000, batch_size=4000, k=4, n_step=n, gamma=gamma)
    buf.extend(episode_boundaries(tagged_rollout()))
    batch = buf.sample()
    env, step = batch["observation"].unbind(-1)
    m = torch.clamp(T - step, max=n)  # the window stops at the episode's last transition (a time limit)
    assert torch.equal(batch["steps_to_next_obs"].squeeze(-1), m.long())
    assert torch.equal(batch["next", "observation"], torch.stack([env, step + m], -1))  # s_{t+m}, same episode
    assert torch.equal(batch["next", "achieved_goal"][:, 0], 10 * env + step + m)
    # rewards for the sampled goal along the window: 0 at the step whose outcome the goal is, else -1
    hit = batch["desired_goal"][:, 0] - 1 - 10 * env  # relabelled: the step the goal came from; real goal: none
    expected = sum(torch.where((k < m) & (step + k != hit), -(gamma ** k), torch.zeros(())) for k in range(n))
    torch.testing.assert_close(batch["next", "reward"].squeeze(-1), expected.float())
    relabelled = ~torch.all(batch["desired_goal"] == GOAL, dim=-1)
    assert (m[~relabelled] == 3).any() and (m == 1).any()
    full = (~relabelled) & (m == 3)
    torch.testing.assert_close(batch["next", "reward"][full].squeeze(-1), torch.full((int(full.sum()),), -(1 + gamma + gamma ** 2)))


def test_a_one_step_buffer_samples_what_it_always_did():
    batch = sample_all()
    assert "steps_to_next_obs" not in batch.keys()


def test_an_n_step_window_stops_at_a_termination_and_keeps_it():
    rollout = tagged_rollout()
    rollout["next", "terminated"][0, 2] = True  # env 0 really ends at step 2: HER's episode cache ends the episode there
    buf = make_her_buffer(reward, capacity=1000, batch_size=4000, k=4, n_step=4, gamma=0.9)
    buf.extend(episode_boundaries(rollout))
    batch = buf.sample()
    env, step = batch["observation"].unbind(-1)
    before = (env == 0) & (step <= 2)
    assert torch.equal(batch["steps_to_next_obs"][before].squeeze(-1), (3 - step[before]).long())
    assert torch.all(batch["next", "terminated"][before]) and not torch.any(batch["next", "terminated"][env == 1])
