"""The DDPG+HER agent: normalisers, actor, critic, their targets, optimisers and exploration.

Hyperparameters follow the paper's appendix, which follows OpenAI baselines' HER: 3 x 256 ReLU
networks, Adam, batch 256, polyak 0.95 applied once per cycle, gamma = 1 - 1/T, and exploration
= a uniformly random action with probability 0.3, else the policy's action plus Gaussian noise of
std 0.2 (on normalised actions, clipped to [-1, 1]). One departure: the action-L2 weight is 0.05,
not baselines' 1.0, which makes the policy creep on scenes whose goals are ~1 m away (README).
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import AdditiveGaussianModule, EGreedyModule
from torchrl.objectives import SoftUpdate

from leaper.learning.config import AgentConfig
from leaper.learning.ddpg import GOAL_N, OBS_N, HERDDPGLoss, make_actor_critic
from leaper.learning.normaliser import RunningNormaliser


def discount(cfg: AgentConfig, horizon: int) -> float:
    """gamma = 1 - 1/T unless configured (baselines' HER: the horizon sets the discount)."""
    return float(cfg.gamma) if cfg.gamma is not None else 1.0 - 1.0 / horizon


class NormaliseInputs(nn.Module):
    """(observation, desired goal) -> their clipped normalised versions, read by actor and critic."""

    def __init__(self, o_norm: RunningNormaliser, g_norm: RunningNormaliser):
        super().__init__()
        self.o_norm, self.g_norm = o_norm, g_norm

    def forward(self, obs: torch.Tensor, goal: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.o_norm(obs), self.g_norm(goal)


class Agent(nn.Module):
    def __init__(self, cfg: AgentConfig, obs_dim: int, goal_dim: int, action_dim: int, horizon: int):
        super().__init__()
        self.cfg = cfg
        self.dims = (obs_dim, goal_dim, action_dim)
        self.gamma = discount(cfg, horizon)
        self.o_norm = RunningNormaliser(obs_dim, cfg.norm_clip)
        self.g_norm = RunningNormaliser(goal_dim, cfg.norm_clip)
        self.normalise = TensorDictModule(NormaliseInputs(self.o_norm, self.g_norm), ["observation", "desired_goal"], [OBS_N, GOAL_N])
        self.actor, self.critic = make_actor_critic(obs_dim, goal_dim, action_dim, cfg.hidden, cfg.layers)
        self.loss = HERDDPGLoss(self.actor, self.critic, gamma=self.gamma, action_l2=cfg.action_l2)
        self.target_updater = SoftUpdate(self.loss, eps=cfg.polyak)
        self.actor_opt = torch.optim.Adam(self.loss.actor_network_params.values(True, True), lr=cfg.lr_actor, fused=True)
        self.critic_opt = torch.optim.Adam(self.loss.value_network_params.values(True, True), lr=cfg.lr_critic, fused=True)
        spec = Bounded(low=-1.0, high=1.0, shape=(action_dim,))
        self.noise = AdditiveGaussianModule(spec, sigma_init=float(cfg.noise_std), sigma_end=float(cfg.noise_std))
        self.random_action = EGreedyModule(spec, eps_init=float(cfg.random_eps), eps_end=float(cfg.random_eps))

    def policy(self, explore: bool) -> TensorDictSequential:
        """The behaviour policy (explore) or the deterministic one, reading observation and desired goal."""
        mods = [self.normalise, self.actor] + ([self.noise, self.random_action] if explore else [])
        return TensorDictSequential(*mods)

    @torch.no_grad()
    def update_normalisers(self, transitions: TensorDictBase) -> None:
        """Statistics from new data: observations, and both the desired and the achieved goals
        (HER feeds achieved goals to the networks as desired goals)."""
        self.o_norm.update(transitions.get("observation"))
        self.g_norm.update(torch.cat([transitions.get("desired_goal"), transitions.get(("next", "achieved_goal"))]))

    def update(self, batch: TensorDictBase) -> dict[str, float]:
        """One gradient step of actor and critic on a (relabelled) batch."""
        with torch.no_grad():
            self.normalise(batch)
            self.normalise(batch.get("next"))
        out = self.loss(batch)
        self.actor_opt.zero_grad(set_to_none=True)
        self.critic_opt.zero_grad(set_to_none=True)
        (out["loss_actor"] + out["loss_value"]).backward()  # one backward: see ddpg.py
        self.actor_opt.step()
        self.critic_opt.step()
        return out

    def update_targets(self) -> None:
        self.target_updater.step()

    def checkpoint_state(self) -> dict:
        return {
            "loss": self.loss.state_dict(),  # actor, critic and both targets
            "o_norm": self.o_norm.state_dict(),
            "g_norm": self.g_norm.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
        }

    def load_checkpoint_state(self, state: dict) -> None:
        self.loss.load_state_dict(state["loss"])
        self.o_norm.load_state_dict(state["o_norm"])
        self.g_norm.load_state_dict(state["g_norm"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
