"""DDPG's networks and loss as OpenAI baselines' HER has them, on TorchRL's `DDPGLoss`.

Networks are goal-conditioned: the actor maps (normalised observation, normalised goal) to a
normalised action tanh(.) in [-1, 1]^d; the critic maps (observation, goal, action) to Q. The
inputs are normalised *before* the networks (keys `obs_n`, `goal_n`, see `agent.normalise`), so
the target networks see the same, current normaliser as the online ones (as in baselines) instead
of a stale polyak-averaged copy of its statistics that DDPGLoss would otherwise make.

`HERDDPGLoss` adds the two details baselines uses and TorchRL's `DDPGLoss` (TorchRL 0.14.1) lacks,
having neither an action penalty nor target clipping: the Bellman target clipped to the range of returns a -1/0 reward
allows, [-1/(1-gamma), 0] (`clip_target`), and an L2 penalty on the actor's actions
(`action_l2_penalty`). Actor and critic losses must be summed and backpropagated once: the actor
loss reads the critic through detached parameters, so it trains only the actor (two separate
backwards through the shared critic graph fail with an in-place modification error).

`FusedHERDDPGUpdate` is the same update (HERDDPGLoss + the agent's two Adams) written as plain
tensor ops with a hand-written backward, for a whole cycle of batches per call; `HERDDPGLoss` stays
the definition and tests hold the two to the same parameters (tests/test_fused_update.py). What it
does differently, none of which changes the arithmetic beyond float rounding:
- the Bellman targets of all the cycle's batches are computed in one pass before the first step:
  the target networks and the normalisers change only between cycles (polyak once per cycle);
- the critic runs once on the stacked [data actions; policy actions] batch (2B rows), the critic
  loss taking weight gradients from the first half only and the actor loss input gradients (with
  respect to the action) from the second half only, which is what the detached critic parameters
  of the actor loss mean;
- no autograd graph, TensorDict, `to_module` parameter swaps or per-update Python beyond the ops:
  gradients are written into persistent `.grad` buffers and the same fused Adams step them.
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


Linears = list[tuple[torch.Tensor, torch.Tensor]]


def linears(params: TensorDictBase, net: nn.Sequential) -> Linears:
    """(weight, bias) of each Linear of `net` as held in a loss's parameter TensorDict (the same tensors)."""
    return [(params["module", "net", str(i), "weight"], params["module", "net", str(i), "bias"])
            for i, m in enumerate(net) if isinstance(m, nn.Linear)]


def mlp_forward(x: torch.Tensor, layers: Linears) -> tuple[torch.Tensor, list[torch.Tensor]]:
    """An `mlp` (Linear, ReLU, ..., Linear) on x; also returns each Linear's input, for `mlp_backward`."""
    inputs = [x]
    for w, b in layers[:-1]:
        x = torch.addmm(b, x, w.t()).relu_()
        inputs.append(x)
    w, b = layers[-1]
    return torch.addmm(b, x, w.t()), inputs


def mlp_backward(d: torch.Tensor, inputs: list[torch.Tensor], layers: Linears, grads: Linears | None,
                 rows: int | None = None, input_block: tuple[slice, slice] | None = None) -> torch.Tensor | None:
    """Backpropagate d (the gradient at the output) through an `mlp` whose Linear inputs `mlp_forward`
    returned. Weight and bias gradients, from the first `rows` rows only when given, are written into
    `grads`; `input_block` = (rows, columns) also returns that block of the gradient at the input."""
    for i in range(len(layers) - 1, -1, -1):
        if grads is not None:
            dw, db = grads[i]
            d_rows, x_rows = (d, inputs[i]) if rows is None else (d[:rows], inputs[i][:rows])
            torch.mm(d_rows.t(), x_rows, out=dw)
            torch.sum(d_rows, 0, out=db)
        if i > 0:
            d = torch.ops.aten.threshold_backward(d.mm(layers[i][0]), inputs[i], 0.0)  # ReLU's backward, as autograd's
    if input_block is None:
        return None
    r, c = input_block
    return d[r].mm(layers[0][0][:, c])


def fused_step_grads(og: torch.Tensor, action: torch.Tensor, y: torch.Tensor, actor: Linears, critic: Linears,
                     action_l2: float):
    """One step's gradients as FusedHERDDPGUpdate computes them, written as one pure function for
    `torch.compile` (agent.compile): returns actor and critic (weight, bias) gradients, and the
    step's Q values [data; policy], policy actions and TD errors."""
    B, dog = og.shape
    h, a_in = og, [og]
    for w, b in actor[:-1]:
        h = torch.relu(h @ w.t() + b)
        a_in.append(h)
    pi = torch.tanh(h @ actor[-1][0].t() + actor[-1][1])
    x = torch.cat([torch.cat([og, action], 1), torch.cat([og, pi], 1)], 0)
    h, c_in = x, [x]
    for w, b in critic[:-1]:
        h = torch.relu(h @ w.t() + b)
        c_in.append(h)
    q = h @ critic[-1][0].t() + critic[-1][1]
    err = q[:B] - y
    d = torch.cat([err * (2.0 / B), torch.full_like(err, -1.0 / B)], 0)
    g_critic = []
    for i in range(len(critic) - 1, -1, -1):
        g_critic.append((d[:B].t() @ c_in[i][:B], d[:B].sum(0)))
        if i > 0:
            d = torch.where(c_in[i] > 0, d @ critic[i][0], 0.0)
    d = (d[B:] @ critic[0][0][:, dog:] + pi * (2.0 * action_l2 / (B * pi.shape[1]))) * (1 - pi * pi)
    g_actor = []
    for i in range(len(actor) - 1, -1, -1):
        g_actor.append((d.t() @ a_in[i], d.sum(0)))
        if i > 0:
            d = torch.where(a_in[i] > 0, d @ actor[i][0], 0.0)
    return g_actor[::-1], g_critic[::-1], q, pi, err


def step_outputs(q: torch.Tensor, pi: torch.Tensor, err: torch.Tensor, y: torch.Tensor, action_l2: float) -> dict[str, torch.Tensor]:
    """HERDDPGLoss's outputs of one fused step, before it changes the weights: q [2B, 1] the critic on
    [data actions; policy actions], pi [B, da] the policy actions, err [B, 1] the TD errors, y [B, 1] the targets."""
    B = err.shape[0]
    l2 = action_l2 * pi.pow(2).mean()
    return {"loss_value": err.pow(2).mean(), "loss_actor": -q[B:].mean() + l2, "pred_value": q[:B].mean(),
            "target_value": y.mean(), "action_l2": l2}


ADAM_HYPERPARAMETERS = ("lr", "beta1", "beta2", "eps", "weight_decay")  # `torch._fused_adam_`'s keyword arguments


def fused_adam_hyperparameters(opt: torch.optim.Optimizer, group: dict) -> tuple | None:
    """`ADAM_HYPERPARAMETERS` of a param group that a direct `torch._fused_adam_` call steps exactly as
    `Adam(fused=True).step()` does; None for settings it does not cover (amsgrad, maximize, AdamW, tensor lr)."""
    if not (isinstance(opt, torch.optim.Adam) and group.get("fused") and not group["amsgrad"]
            and not group["maximize"] and not group.get("decoupled_weight_decay", False)
            and not isinstance(group["lr"], torch.Tensor)):
        return None
    return (group["lr"], *group["betas"], group["eps"], group["weight_decay"])


class FusedHERDDPGUpdate:
    """A cycle of HERDDPGLoss updates with the agent's optimisers, without autograd (see module doc).

    `__call__(o_n, g_n, action, reward, not_terminated, next_o_n, next_g_n, n)` takes the normalised
    inputs of n batches stacked batch after batch ([n * B, ...]) and makes n gradient steps.
    """

    def __init__(self, loss: HERDDPGLoss, actor_opt: torch.optim.Optimizer, critic_opt: torch.optim.Optimizer,
                 compile: bool = False):
        self.loss, self.actor_opt, self.critic_opt = loss, actor_opt, critic_opt
        self.actor_net = loss.actor_network.module.net
        self.critic_net = loss.value_network.module.net
        self.gamma, self.action_l2 = loss.gamma, loss.action_l2
        self._grads: dict[int, torch.Tensor] = {}
        self.direct_adam = True  # False: Adam.step() per optimiser (the benchmark measures what the shortcut buys)
        # agent.compile: each step's math compiled (inductor) as one function; compiled on the first call
        self.compiled = torch.compile(fused_step_grads, fullgraph=True, dynamic=False) if compile else None

    def _grad_buffers(self, layers: Linears) -> Linears:
        """Persistent .grad tensors of these parameters (re-attached if someone set .grad to None)."""
        out = []
        for pair in layers:
            gs = []
            for p in pair:
                g = self._grads.get(id(p))
                if g is None or g.shape != p.shape or g.device != p.device:
                    g = self._grads[id(p)] = torch.empty_like(p)
                if p.grad is not g:
                    p.grad = g
                gs.append(g)
            out.append((gs[0], gs[1]))
        return out

    @torch.no_grad()
    def targets(self, next_og: torch.Tensor) -> torch.Tensor:
        """The bootstrap term Q'(s', pi'(s')) of the TD(0) targets, from the target networks: [N, 1]."""
        t_actor = linears(self.loss.target_actor_network_params, self.actor_net)
        t_critic = linears(self.loss.target_value_network_params, self.critic_net)
        a2 = mlp_forward(next_og, t_actor)[0].tanh_()
        return mlp_forward(torch.cat([next_og, a2], 1), t_critic)[0]

    @torch.no_grad()
    def bellman_targets(self, reward, not_terminated, next_o_n, next_g_n) -> torch.Tensor:
        """TD0Estimator's r + gamma * (1 - terminated) * Q'(s', pi'(s')), then HERDDPGLoss's clip: [N, 1]."""
        gamma = torch.tensor(self.gamma, dtype=reward.dtype, device=reward.device)  # TorchRL keeps gamma as a tensor
        return clip_target(reward + gamma * not_terminated * self.targets(torch.cat([next_o_n, next_g_n], 1)), self.gamma)

    def _adam_plan(self) -> list[tuple[dict, list[list[torch.Tensor]]]] | None:
        """The two Adams' steps as direct `torch._fused_adam_` calls, one per set of equal
        hyperparameters (one call for actor and critic when their learning rates agree): the same
        kernel `Adam(fused=True).step()` runs, without its per-call grouping and scalar conversions.
        None (use `.step()`) until both have state, or for settings this shortcut does not cover."""
        if not self.direct_adam:
            return None
        plan: dict[tuple, list[list[torch.Tensor]]] = {}
        for opt in (self.actor_opt, self.critic_opt):
            for group in opt.param_groups:
                key = fused_adam_hyperparameters(opt, group)
                if key is None:
                    return None
                lists = plan.setdefault(key, [[], [], [], [], []])
                for p in group["params"]:
                    state = opt.state.get(p)
                    if not state or p.grad is None:
                        return None
                    for lst, t in zip(lists, (p, p.grad, state["exp_avg"], state["exp_avg_sq"], state["step"])):
                        lst.append(t)
        return [(dict(zip(ADAM_HYPERPARAMETERS, key)), lists) for key, lists in plan.items()]

    def _step(self, plan) -> None:
        if plan is None:
            self.actor_opt.step()
            self.critic_opt.step()
            return
        for hp, (params, grads, exp_avgs, exp_avg_sqs, steps) in plan:
            torch._foreach_add_(steps, 1)
            torch._fused_adam_(params, grads, exp_avgs, exp_avg_sqs, [], steps, amsgrad=False, maximize=False,
                               grad_scale=None, found_inf=None, **hp)

    @torch.no_grad()
    def __call__(self, o_n, g_n, action, reward, not_terminated, next_o_n, next_g_n, n: int) -> dict[str, torch.Tensor]:
        loss = self.loss
        actor = linears(loss.actor_network_params, self.actor_net)
        critic = linears(loss.value_network_params, self.critic_net)
        g_actor, g_critic = self._grad_buffers(actor), self._grad_buffers(critic)
        y = self.bellman_targets(reward, not_terminated, next_o_n, next_g_n)
        og = torch.cat([o_n, g_n], 1)
        if self.compiled is not None:
            return self._compiled_steps(og, action, y, actor, critic, n)
        N, dog = og.shape
        B, da = N // n, action.shape[1]
        # The critic's input of every step: [data actions; policy actions (written at each step)].
        x_all = torch.empty(n, 2, B, dog + da, dtype=og.dtype, device=og.device)
        x_all[:, :, :, :dog] = og.view(n, 1, B, dog)
        x_all[:, 0, :, dog:] = action.view(n, B, da)
        d_q = torch.empty(2 * B, 1, dtype=og.dtype, device=og.device)
        d_q[B:] = -1.0 / B  # d (-mean(Q(s, pi(s)))) / dQ: the actor loss's half
        l2_scale = 2.0 * self.action_l2 / (B * da)
        adam = self._adam_plan()
        out: dict[str, torch.Tensor] = {}
        for i in range(n):
            rows = slice(i * B, (i + 1) * B)
            x = x_all[i].view(2 * B, dog + da)
            pi = x[B:, dog:]
            z, a_inputs = mlp_forward(og[rows], actor)
            torch.tanh(z, out=pi)
            q, c_inputs = mlp_forward(x, critic)
            err = q[:B] - y[rows]
            torch.mul(err, 2.0 / B, out=d_q[:B])  # d mean((Q(s, a) - y)^2) / dQ: the critic loss's half
            # critic weights: the critic loss (first half); the action: the actor loss (second half)
            d_pi = mlp_backward(d_q, c_inputs, critic, g_critic, rows=B, input_block=(slice(B, None), slice(dog, None)))
            d_pi.add_(pi, alpha=l2_scale)  # + d (l2 * mean(pi^2)) / dpi
            d_z = d_pi.mul_(1.0 - pi * pi)  # tanh's backward
            mlp_backward(d_z, a_inputs, actor, g_actor)
            if i == n - 1:  # HERDDPGLoss's outputs, of the last step, before it changes the weights
                out = step_outputs(q, pi, err, y[rows], self.action_l2)
            self._step(adam)
            if adam is None:
                adam = self._adam_plan()
        return out

    def _compiled_steps(self, og, action, y, actor: Linears, critic: Linears, n: int) -> dict[str, torch.Tensor]:
        """The steps with `fused_step_grads` compiled: fresh gradient tensors each step become .grad."""
        B = og.shape[0] // n
        params = [p for pair in actor + critic for p in pair]
        actor_d = [(w.detach(), b.detach()) for w, b in actor]
        critic_d = [(w.detach(), b.detach()) for w, b in critic]
        out: dict[str, torch.Tensor] = {}
        for i in range(n):
            rows = slice(i * B, (i + 1) * B)
            g_actor, g_critic, q, pi, err = self.compiled(og[rows], action[rows], y[rows], actor_d, critic_d, self.action_l2)
            for p, g in zip(params, [g for pair in g_actor + g_critic for g in pair]):
                p.grad = g
            if i == n - 1:
                out = step_outputs(q, pi, err, y[rows], self.action_l2)
            self._step(self._adam_plan())
        return out
