"""DDPG's networks and loss as OpenAI baselines' HER has them, on TorchRL's `DDPGLoss`.

Networks are goal-conditioned: the actor maps (normalised observation, normalised goal) to a
normalised action tanh(.) in [-1, 1]^d; the critic maps (observation, goal, action) to Q. The
inputs are normalised *before* the networks (keys `obs_n`, `goal_n`, see `agent.normalise`), so
the target networks see the same, current normaliser as the online ones (as in baselines) instead
of a stale polyak-averaged copy of its statistics that DDPGLoss would otherwise make.

`HERDDPGLoss` adds the two details baselines uses and TorchRL's `DDPGLoss` lacks
(../shared/DEPENDENCIES.md): the Bellman target clipped to the range of returns a -1/0 reward
allows, [-1/(1-gamma), 0] (`clip_target`), and an L2 penalty on the actor's actions
(`action_l2_penalty`). Actor and critic losses must be summed and backpropagated once: the actor
loss reads the critic through detached parameters, so it trains only the actor.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.objectives import DDPGLoss
from torchrl.objectives.utils import ValueEstimators, distance_loss

OBS_N, GOAL_N = "obs_n", "goal_n"


def mlp(inputs: int, outputs: int, hidden: int, layers: int) -> nn.Sequential:
    mods: list[nn.Module] = []
    width = inputs
    for _ in range(layers):
        mods += [nn.Linear(width, hidden), nn.ReLU()]
        width = hidden
    mods.append(nn.Linear(width, outputs))
    return nn.Sequential(*mods)


class GoalActor(nn.Module):
    """pi(s, g): normalised action in [-1, 1]^action_dim."""

    def __init__(self, obs_dim: int, goal_dim: int, action_dim: int, hidden: int = 256, layers: int = 3):
        super().__init__()
        self.net = mlp(obs_dim + goal_dim, action_dim, hidden, layers)

    def forward(self, obs_n: torch.Tensor, goal_n: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.net(torch.cat([obs_n, goal_n], dim=-1)))


class GoalCritic(nn.Module):
    """Q(s, g, a) with a the normalised action."""

    def __init__(self, obs_dim: int, goal_dim: int, action_dim: int, hidden: int = 256, layers: int = 3):
        super().__init__()
        self.net = mlp(obs_dim + goal_dim + action_dim, 1, hidden, layers)

    def forward(self, obs_n: torch.Tensor, goal_n: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([obs_n, goal_n, action], dim=-1))


def make_actor_critic(obs_dim: int, goal_dim: int, action_dim: int, hidden: int, layers: int):
    actor = TensorDictModule(GoalActor(obs_dim, goal_dim, action_dim, hidden, layers), [OBS_N, GOAL_N], ["action"])
    critic = TensorDictModule(
        GoalCritic(obs_dim, goal_dim, action_dim, hidden, layers), [OBS_N, GOAL_N, "action"], ["state_action_value"]
    )
    return actor, critic


def clip_target(target: torch.Tensor, gamma: float) -> torch.Tensor:
    """Clip Bellman targets to [-1/(1-gamma), 0]: with rewards in {-1, 0} no return lies outside.

    Baselines' HER clips this way (clip_return); it keeps early, wildly optimistic or pessimistic
    bootstrapped values from running away.
    """
    return target.clamp(min=-1.0 / (1.0 - gamma), max=0.0)


def action_l2_penalty(action: torch.Tensor, weight: float) -> torch.Tensor:
    """weight * mean(a^2) on normalised actions: baselines' `action_l2`, keeps tanh out of saturation."""
    return weight * action.pow(2).mean()


class HERDDPGLoss(DDPGLoss):
    """TorchRL's DDPGLoss with baselines' target clipping and action-L2 penalty (see module doc)."""

    def __init__(self, actor: TensorDictModule, critic: TensorDictModule, gamma: float, action_l2: float):
        # Baselines keeps a target actor too (delay_actor): DDPGLoss defaults to the online actor.
        super().__init__(actor, critic, delay_actor=True, delay_value=True)
        self.make_value_estimator(ValueEstimators.TD0, gamma=gamma)
        self.gamma = float(gamma)
        self.action_l2 = float(action_l2)

    def loss_value(self, tensordict: TensorDictBase) -> tuple[torch.Tensor, dict]:
        td_copy = tensordict.select(*self.value_network.in_keys, strict=False).detach()
        with self.value_network_params.to_module(self.value_network, preserve_module_state=False):
            self.value_network(td_copy)
        pred = td_copy.get(self.tensor_keys.state_action_value).squeeze(-1)
        with torch.no_grad():
            target = self.value_estimator.value_estimate(tensordict, target_params=self._cached_target_params).squeeze(-1)
            target = clip_target(target, self.gamma)
        loss = distance_loss(pred, target, loss_function=self.loss_function).mean()
        return loss, {"pred_value": pred.detach().mean(), "target_value": target.mean()}

    def loss_actor(self, tensordict: TensorDictBase) -> tuple[torch.Tensor, dict]:
        td_copy = tensordict.select(*self.actor_in_keys, *self.value_exclusive_keys, strict=False).detach()
        with self.actor_network_params.to_module(self.actor_network, preserve_module_state=False):
            td_copy = self.actor_network(td_copy)
        with self._cached_detached_value_params.to_module(self.value_network, preserve_module_state=False):
            td_copy = self.value_network(td_copy)
        q = td_copy.get(self.tensor_keys.state_action_value).squeeze(-1)
        l2 = action_l2_penalty(td_copy.get("action"), self.action_l2)
        return -q.mean() + l2, {"action_l2": l2.detach()}

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        loss_value, meta = self.loss_value(tensordict)
        loss_actor, meta_actor = self.loss_actor(tensordict)
        return TensorDict({"loss_actor": loss_actor, "loss_value": loss_value, **meta, **meta_actor}, batch_size=[])
