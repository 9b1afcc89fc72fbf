"""The fused update (agent.update=fused) is HERDDPGLoss's update: same parameters after N steps.

Two agents start from the same weights and normalisers; one makes N steps of `Agent.update`
(TorchRL's HERDDPGLoss, autograd, the two Adams), the other one call of `Agent.update_fused` on the
same N batches. Actor, critic, their Adam moments and the loss outputs must agree to float rounding.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from leaper.envs.base import sparse_reward
from leaper.errors import ConfigError
from leaper.learning.agent import Agent, interleave
from leaper.learning.config import AgentConfig, TrainConfig
from leaper.learning.her import make_her_buffer

OBS, GOAL, ACT, T = 7, 2, 3, 10


def random_episodes(episodes: int, seed: int = 0) -> TensorDict:
    """Transitions of `episodes` random-walk episodes of T steps, last step done (a time limit)."""
    g = torch.Generator().manual_seed(seed)
    n = episodes * T
    ag = torch.randn(episodes, T + 1, GOAL, generator=g).cumsum(1) * 0.1
    done = torch.zeros(episodes, T, 1, dtype=torch.bool)
    done[:, -1] = True
    goal = torch.randn(episodes, 1, GOAL, generator=g).expand(episodes, T, GOAL)
    obs = torch.randn(episodes, T + 1, OBS, generator=g)
    td = TensorDict({
        "observation": obs[:, :-1], "achieved_goal": ag[:, :-1], "desired_goal": goal,
        "action": torch.rand(episodes, T, ACT, generator=g) * 2 - 1,
        "next": {"observation": obs[:, 1:], "achieved_goal": ag[:, 1:], "desired_goal": goal,
                 "reward": -torch.ones(episodes, T, 1), "done": done,
                 # a few true terminations, so that the (1 - terminated) factor is exercised
                 "terminated": torch.rand(episodes, T, 1, generator=g) < 0.1},
    }, batch_size=[episodes, T])
    return td.reshape(n)


def reward(ag, g):
    return sparse_reward(ag, g, 0.1)


def agents(cfg: AgentConfig) -> tuple[Agent, Agent]:
    torch.manual_seed(0)
    a = Agent(cfg, OBS, GOAL, ACT, horizon=T)
    data = random_episodes(50)
    a.update_normalisers(data)
    with torch.no_grad():  # targets different from the online networks, as after polyak steps
        for p in a.loss.target_value_network_params.values(True, True):
            p.add_(0.05 * torch.randn_like(p))
    b = Agent(cfg, OBS, GOAL, ACT, horizon=T)
    b.load_checkpoint_state(copy.deepcopy(a.checkpoint_state()))  # weights, targets, normalisers
    return a, b


def weights(agent: Agent) -> dict[str, torch.Tensor]:
    out = {f"actor.{k}": v for k, v in agent.loss.actor_network_params.items(True, True)}
    out.update({f"critic.{k}": v for k, v in agent.loss.value_network_params.items(True, True)})
    return out


def params(agent: Agent) -> dict[str, torch.Tensor]:
    """Weights and the Adam moments."""
    out = weights(agent)
    for name, opt in (("actor_opt", agent.actor_opt), ("critic_opt", agent.critic_opt)):
        for i, p in enumerate(opt.param_groups[0]["params"]):
            for key in ("exp_avg", "exp_avg_sq"):
                out[f"{name}.{i}.{key}"] = opt.state[p][key]
    return out


def assert_same(a: Agent, b: Agent, rtol=1e-4, atol=1e-5) -> None:
    pa, pb = params(a), params(b)
    assert pa.keys() == pb.keys()
    worst = max(((pa[k] - pb[k]).abs().max().item(), k) for k in pa)
    for k in pa:
        torch.testing.assert_close(pb[k], pa[k], rtol=rtol, atol=atol, msg=lambda m, k=k: f"{k} (worst {worst}): {m}")


@pytest.mark.parametrize("hidden,layers,batch,n,compile", [(64, 2, 32, 20, False), (256, 3, 256, 10, False),
                                                         pytest.param(32, 2, 16, 6, True, marks=pytest.mark.slow)])
def test_fused_update_equals_torchrl_eager_update(hidden, layers, batch, n, compile):
    """agent.compile=true is tested on small networks only: its compile took ~4 minutes on the loaded 2-core machine."""
    torch.set_num_threads(1)
    cfg = AgentConfig(hidden=hidden, layers=layers, batch_size=batch, action_l2=1.0).validate()
    eager, fused = agents(cfg)
    if compile:
        fused.fused.__init__(fused.loss, fused.actor_opt, fused.critic_opt, compile=True)
    buffer = make_her_buffer(reward, 10_000, batch, k=4)
    buffer.extend(random_episodes(50, seed=1))
    batches = [buffer.sample() for _ in range(n)]
    for b in batches:
        out_e = eager.update(b.clone())
    out_f = fused.update_fused(torch.cat(batches), n)
    assert_same(eager, fused)
    for key in ("loss_value", "loss_actor", "pred_value", "target_value", "action_l2"):
        torch.testing.assert_close(out_f[key], out_e[key].detach(), rtol=1e-4, atol=1e-5)
    # the parameters moved (the test is not vacuous)
    start = agents(cfg)[0].loss.actor_network_params["module", "net", "0", "weight"]
    assert (eager.loss.actor_network_params["module", "net", "0", "weight"] - start).abs().max() > 1e-3


def test_n_step_batches_give_the_fused_and_the_torchrl_update_the_same_targets():
    """agent.n_step: TorchRL's TD0 discounts the bootstrap by gamma ** steps_to_next_obs, the fused update by its
    folded (1 - terminated) factor; the same batches must give the same parameters (windows of 1-3 steps, some terminated)."""
    torch.set_num_threads(1)
    cfg = AgentConfig(hidden=64, layers=2, batch_size=32, n_step=3).validate()
    eager, fused = agents(cfg)
    buffer = make_her_buffer(reward, 10_000, 32, k=4, n_step=3, gamma=eager.gamma)
    buffer.extend(random_episodes(50, seed=1))
    batches = [buffer.sample() for _ in range(8)]
    steps = torch.cat([b["steps_to_next_obs"] for b in batches])
    assert set(steps.unique().tolist()) == {1, 2, 3}
    for b in batches:
        out_e = eager.update(b.clone())
    out_f = fused.update_fused(torch.cat(batches), 8)
    assert_same(eager, fused)
    torch.testing.assert_close(out_f["target_value"], out_e["target_value"].detach(), rtol=1e-4, atol=1e-5)
    one_step = agents(AgentConfig(hidden=64, layers=2, batch_size=32).validate())[0]
    for b in batches:  # without steps_to_next_obs the same rows would bootstrap with gamma: a different update
        b = b.clone()
        del b["steps_to_next_obs"]
        one_step.update(b)
    key = "critic.('module', 'net', '0', 'weight')"
    assert (weights(one_step)[key] - weights(eager)[key]).abs().max() > 1e-6


def test_one_sample_per_cycle_deals_relabelled_rows_into_every_batch():
    """interleave gives each batch rows i, i + n, ...: HER puts its relabelled rows first in a sample."""
    x = torch.arange(12.0).reshape(12, 1)
    assert interleave(x, 3).flatten().tolist() == [0, 3, 6, 9, 1, 4, 7, 10, 2, 5, 8, 11]
    relabelled = (torch.arange(40 * 256) < int(40 * 256 * 0.8)).float().unsqueeze(1)
    share = interleave(relabelled, 40).reshape(40, 256).mean(1)
    assert share.min() >= 204 / 256 and share.max() <= 205 / 256


def test_update_cycle_uses_the_configured_path_and_both_learn_the_same_way():
    """One cycle through update_cycle with either path: n steps, every weight moved."""
    torch.set_num_threads(1)
    cfg = AgentConfig(hidden=32, layers=2, batch_size=16).validate()
    for update in ("fused", "torchrl"):
        agent = agents(AgentConfig(**{**cfg.__dict__, "update": update}).validate())[0]
        buffer = make_her_buffer(reward, 10_000, 16, k=4)
        buffer.extend(random_episodes(20, seed=2))
        before = {k: v.clone() for k, v in weights(agent).items()}
        out = agent.update_cycle(buffer, 5)
        assert float(out["loss_value"]) >= 0 and np.isfinite(float(out["loss_actor"]))
        assert agent.actor_opt.state[agent.actor_opt.param_groups[0]["params"][0]]["step"].item() == 5
        assert all((before[k] != v).any() for k, v in weights(agent).items())


def test_device_option():
    assert TrainConfig(device="cpu").validate().device == "cpu"
    TrainConfig(device="cuda:1").validate()
    with pytest.raises(ConfigError, match="train.device"):
        TrainConfig(device="tpu").validate()
    with pytest.raises(ConfigError, match="agent.update"):
        AgentConfig(update="compiled").validate()
    if not torch.cuda.is_available():
        with pytest.raises(ConfigError, match="CUDA is not available"):
            Agent(AgentConfig(hidden=8, layers=1), OBS, GOAL, ACT, horizon=T, device="cuda")
