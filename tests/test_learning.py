"""The learner learns: DDPG+HER (TorchRL) on a tiny goal-reaching task, and the loss's baselines details.

`PointReach` is a real (tiny) GoalEnv: a point on a plane is velocity-controlled to a goal disc
with the sparse -1/0 reward; it is small enough that the whole learner runs in seconds.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from leaper.envs.base import Step, sparse_reward
from leaper.learning.config import AgentConfig, TrainConfig
from leaper.learning.ddpg import action_l2_penalty, clip_target
from leaper.learning.reset import ResetDistribution
from leaper.learning.trainer import Trainer


class PointReach:
    """A point in [-1, 1]^2 moved by velocity actions (|v| <= 1, dt 0.1) to a goal disc of radius 0.1."""

    obs_dim = goal_dim = action_dim = 2
    state_shape = (2,)

    def __init__(self, num_envs: int, seed: int, horizon: int = 20, goal=(0.3, 0.3)):
        self.num_envs, self.horizon = num_envs, horizon
        self.action_high = np.ones(2, dtype=np.float32)
        self.goal = np.broadcast_to(np.asarray(goal, dtype=np.float32), (num_envs, 2)).copy()
        self.rng = np.random.default_rng(seed)
        self.pos = np.zeros((num_envs, 2))
        self.t = np.zeros(num_envs, dtype=int)

    def sample_start(self, rng, n):
        return rng.uniform(-0.15, 0.15, size=(n, 2))

    def compute_reward(self, achieved_goal, desired_goal):
        return sparse_reward(achieved_goal, desired_goal, 0.1)

    def reset(self, states=None, mask=None):
        idx = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        self.pos[idx] = self.sample_start(self.rng, len(idx)) if states is None else np.asarray(states).reshape(-1, 2)
        self.t[idx] = 0
        return self.observe()

    def observe(self):
        p = self.pos.astype(np.float32)
        return {"observation": p.copy(), "achieved_goal": p.copy(), "desired_goal": self.goal.copy()}

    def step(self, action):
        self.pos = np.clip(self.pos + 0.1 * np.clip(action, -1, 1), -1, 1)
        self.t += 1
        o = self.observe()
        r = self.compute_reward(o["achieved_goal"], o["desired_goal"])
        done = self.t >= self.horizon
        return Step(o["observation"], o["achieved_goal"], o["desired_goal"], r, done, r == 0, np.zeros(self.num_envs, bool))

    def get_states(self):
        return self.pos.copy()

    def rng_state(self):
        return self.rng.bit_generator.state

    def set_rng_state(self, s):
        self.rng.bit_generator.state = s

    def close(self):
        pass


def small_agent(**kw) -> AgentConfig:
    return AgentConfig(hidden=64, layers=2, batch_size=128, **kw).validate()


def reach_trainer(seed=0, episodes=120, callbacks=(), **train_kw) -> Trainer:
    env, eval_env = PointReach(4, seed), PointReach(10, seed + 1000)
    resets = ResetDistribution({"start": env.sample_start}, {"start": 1.0})
    cfg = TrainConfig(**{"episodes": episodes, "num_envs": 4, "updates_per_cycle": 20, "eval_every": 40, "eval_episodes": 20,
                         "record_rollouts": 0, **train_kw}).validate()
    # action_l2 0.1: with this task's short horizon the Q range is ~20x smaller than Env 1's, and
    # baselines' 1.0 then dominates the actor loss far from the goal (measured: 0.56-0.84 vs 1.0 success).
    return Trainer(env, eval_env, resets, small_agent(action_l2=0.1), cfg, seed=seed, callbacks=callbacks)


def test_ddpg_her_learns_a_goal_reaching_task():
    torch.set_num_threads(1)
    trainer = reach_trainer(episodes=120)
    history = trainer.train()
    assert history[0]["episodes"] == 0 and history[-1]["episodes"] == 120
    assert history[0]["success_rate"] < 0.5  # it does not start solved
    final = trainer.evaluate(50)
    assert final.success_rate >= 0.8, [r["success_rate"] for r in history]


def test_targets_are_clipped_to_the_return_range():
    gamma = 0.98
    t = torch.tensor([-80.0, -50.0, -3.0, 0.0, 0.7])
    assert torch.equal(clip_target(t, gamma), torch.tensor([-50.0, -50.0, -3.0, 0.0, 0.0]))


def test_action_l2_penalty_is_weighted_mean_square():
    a = torch.tensor([[1.0, -1.0], [0.5, 0.0]])
    assert action_l2_penalty(a, 2.0).item() == pytest.approx(2.0 * (1 + 1 + 0.25) / 4)


def test_loss_target_is_clipped_bellman_backup_and_actor_loss_has_l2():
    """HERDDPGLoss's critic target = clip(r + gamma * Q'(s', pi'(s'))), bootstrapping at time limits."""
    from tensordict import TensorDict

    from leaper.learning.agent import Agent

    torch.manual_seed(0)
    agent = Agent(small_agent(action_l2=1.0), 2, 2, 2, horizon=20)
    B = 8
    td = TensorDict({"observation": torch.randn(B, 2), "desired_goal": torch.randn(B, 2), "action": torch.rand(B, 2) * 2 - 1,
                     "next": {"observation": torch.randn(B, 2), "desired_goal": torch.randn(B, 2),
                              "reward": -torch.ones(B, 1), "done": torch.ones(B, 1, dtype=torch.bool),
                              "terminated": torch.zeros(B, 1, dtype=torch.bool)}}, [B])
    agent.normalise(td)
    agent.normalise(td["next"])
    # The output layer of 2 hidden layers is net.4. Make the target critic very pessimistic so clipping shows.
    with torch.no_grad():
        agent.loss.target_value_network_params["module", "net", "4", "bias"].fill_(-1000.0)
    out = agent.loss(td)
    assert out["target_value"].item() == pytest.approx(-1.0 / (1.0 - agent.gamma))
    with torch.no_grad():
        agent.loss.target_value_network_params["module", "net", "4", "bias"].fill_(0.0)
        agent.loss.target_value_network_params["module", "net", "4", "weight"].zero_()
    out = agent.loss(td)
    assert out["target_value"].item() == pytest.approx(-1.0)  # r + gamma * 0: done (a time limit) still bootstraps
    assert out["action_l2"].item() > 0


def test_train_device_goes_through_the_one_code_path():
    """train.device=cpu: the agent, its collector policy and the evaluation policy live on the CPU,
    and the evaluation policy shares the agent's weights (on another device it gets host copies)."""
    torch.set_num_threads(1)
    trainer = reach_trainer(episodes=8, device="cpu")
    assert trainer.agent.device == torch.device("cpu")
    net = trainer.policy().net
    assert net.actor is trainer.agent.actor.module and net.o_norm is trainer.agent.o_norm
    trainer.train()
    assert trainer.counters["updates"] == 2 * 20  # two cycles of updates_per_cycle, through Agent.update_cycle
