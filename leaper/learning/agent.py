"""The DDPG+HER agent: normalisers, actor, critic, their targets, optimisers and exploration.

Hyperparameters follow the paper's appendix, which follows OpenAI baselines' HER: 3 x 256 ReLU
networks, Adam, batch 256, polyak 0.95 applied once per cycle, gamma = 1 - 1/T, and exploration
= a uniformly random action with probability 0.3, else the policy's action plus Gaussian noise of
std 0.2 (on normalised actions, clipped to [-1, 1]). One departure: the action-L2 weight is 0.05,
not baselines' 1.0, which makes the policy creep on scenes whose goals are ~1 m away (README).

`update_cycle(buffer, n)` is the cycle's n gradient steps. With `agent.update=fused` (the default)
it draws the n batches in one HER sample and runs `ddpg.FusedHERDDPGUpdate`; with
`agent.update=torchrl` it makes n calls of `update(buffer.sample())`, HERDDPGLoss with autograd,
the reference that the fused path is tested against. Both run on `device` (train.device); the
replay buffer stays in host memory and batches are moved to the device once per cycle.
"""

from __future__ import annotations

import copy
import warnings

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import AdditiveGaussianModule, EGreedyModule
from torchrl.objectives import SoftUpdate

from leaper.errors import ConfigError
from leaper.learning.config import AgentConfig
from leaper.learning.ddpg import GOAL_N, OBS_N, FusedHERDDPGUpdate, HERDDPGLoss, make_actor_critic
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


def torch_device(name: str) -> torch.device:
    """train.device as a torch.device; a CUDA device on a machine without one is refused in one line."""
    device = torch.device(name)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ConfigError(f"train.device={name}: CUDA is not available on this machine (train.device=cpu)")
    return device


def interleave(x: torch.Tensor, n: int) -> torch.Tensor:
    """Rows of one sample of n * B deal round-robin into n batches of B, stacked: batch i gets rows
    i, i + n, ...: each batch then holds its share of the HER-relabelled rows, which
    HERReplayBuffer puts first in a sample (~her_ratio of every batch, as n samples of B give)."""
    return x.reshape(-1, n, *x.shape[1:]).transpose(0, 1).reshape(x.shape)


class Agent(nn.Module):
    def __init__(self, cfg: AgentConfig, obs_dim: int, goal_dim: int, action_dim: int, horizon: int,
                 device: str | torch.device = "cpu"):
        super().__init__()
        self.device = torch_device(str(device))
        self.cfg = cfg
        self.dims = (obs_dim, goal_dim, action_dim)
        self.gamma = discount(cfg, horizon)
        self.o_norm = RunningNormaliser(obs_dim, cfg.norm_clip)
        self.g_norm = RunningNormaliser(goal_dim, cfg.norm_clip)
        self.normalise = TensorDictModule(NormaliseInputs(self.o_norm, self.g_norm), ["observation", "desired_goal"], [OBS_N, GOAL_N])
        self.actor, self.critic = make_actor_critic(obs_dim, goal_dim, action_dim, cfg.hidden, cfg.layers)
        self.loss = HERDDPGLoss(self.actor, self.critic, gamma=self.gamma, action_l2=cfg.action_l2)
        self.to(self.device)  # before the optimisers and the target updater take the parameters
        self.target_updater = SoftUpdate(self.loss, eps=cfg.polyak)
        self.actor_opt = torch.optim.Adam(self.loss.actor_network_params.values(True, True), lr=cfg.lr_actor, fused=True)
        self.critic_opt = torch.optim.Adam(self.loss.value_network_params.values(True, True), lr=cfg.lr_critic, fused=True)
        spec = Bounded(low=-1.0, high=1.0, shape=(action_dim,))
        self.noise = AdditiveGaussianModule(spec, sigma_init=float(cfg.noise_std), sigma_end=float(cfg.noise_std))
        self.random_action = EGreedyModule(spec, eps_init=float(cfg.random_eps), eps_end=float(cfg.random_eps))
        self.noise.to(self.device)
        self.random_action.to(self.device)
        self.fused = FusedHERDDPGUpdate(self.loss, self.actor_opt, self.critic_opt, compile=cfg.compile)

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

    def update_cycle(self, buffer, n: int) -> dict[str, torch.Tensor]:
        """The cycle's n gradient steps on relabelled batches from the HER buffer (see module doc);
        returns the last step's loss outputs."""
        if self.cfg.update == "torchrl":
            for _ in range(n):
                out = self.update(buffer.sample().to(self.device))
            return out
        return self.fused(*self.cycle_inputs(buffer, n), n)

    def cycle_inputs(self, buffer, n: int) -> tuple[torch.Tensor, ...]:
        """The fused update's inputs for the cycle's n steps: one HER sample of n batches, normalised
        (what `update_cycle` feeds `FusedHERDDPGUpdate`; `seeds.SeedBatch` stacks several agents' of them)."""
        with warnings.catch_warnings():  # the buffer's own batch_size is one batch: "the sample's prevails", as meant
            warnings.filterwarnings("ignore", "Got conflicting batch_sizes", UserWarning)
            batches = buffer.sample(n * self.cfg.batch_size)
        return self.fused_inputs(batches, n, interleaved=True)

    @torch.no_grad()
    def fused_inputs(self, batches: TensorDictBase, n: int, interleaved: bool = False) -> tuple[torch.Tensor, ...]:
        """(o_n, g_n, action, reward, not_terminated, next_o_n, next_g_n) of n batches stacked batch
        after batch, or of one sample of n * B whose rows `interleave` deals into the n batches."""
        def get(key, norm=None):
            x = batches.get(key).to(self.device, non_blocking=True)
            x = interleave(x, n) if interleaved else x
            return norm(x) if norm is not None else x

        not_terminated = (~get(("next", "terminated"))).float()
        if "steps_to_next_obs" in batches.keys():  # n-step returns: the bootstrap is gamma ** m, not gamma
            not_terminated = not_terminated * self.gamma ** (get("steps_to_next_obs").float() - 1)
        return (get("observation", self.o_norm), get("desired_goal", self.g_norm), get("action").float(),
                get(("next", "reward")).float(), not_terminated, get(("next", "observation"), self.o_norm),
                get(("next", "desired_goal"), self.g_norm))

    @torch.no_grad()
    def update_fused(self, batches: TensorDictBase, n: int, interleaved: bool = False) -> dict[str, torch.Tensor]:
        """n gradient steps of `FusedHERDDPGUpdate` on `fused_inputs(batches, n, interleaved)`."""
        return self.fused(*self.fused_inputs(batches, n, interleaved), n)

    def update(self, batch: TensorDictBase) -> TensorDictBase:
        """One gradient step of actor and critic on a (relabelled) batch: HERDDPGLoss and autograd; returns the
        step's loss outputs, detached (the fused path's are no-grad too)."""
        with torch.no_grad():
            self.normalise(batch)
            self.normalise(batch.get("next"))
        out = self.loss(batch)
        self.actor_opt.zero_grad(set_to_none=True)
        self.critic_opt.zero_grad(set_to_none=True)
        (out["loss_actor"] + out["loss_value"]).backward()  # one backward: see ddpg.py
        self.actor_opt.step()
        self.critic_opt.step()
        return out.detach()

    def update_targets(self) -> None:
        self.target_updater.step()

    def policy_modules(self) -> tuple[nn.Module, nn.Module, nn.Module]:
        """(actor, observation normaliser, goal normaliser) in host memory for a `PolicyNet`: the
        agent's own modules on the CPU (they share its weights), copies of them on another device."""
        mods = (self.actor.module, self.o_norm, self.g_norm)
        if self.device.type == "cpu":
            return mods
        return tuple(copy.deepcopy(m).to("cpu") for m in mods)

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
