"""Algorithm 1 with DDPG+HER as the off-policy learner: the training loop, reusable by any GoalEnv.

Each cycle (baselines' HER, one worker): every env of the batch plays one episode from an initial
state of the reset distribution (TorchRL's Collector over `GoalEnvTorchRL`), the episodes go into
the HER buffer and the normalisers, then `updates_per_cycle` gradient steps on relabelled batches,
then one polyak step of the targets. Every `eval_every` episodes the deterministic policy is
evaluated from S on a separate env and a metrics row is emitted to the callbacks.

Every finished training episode that started from a plan state is reported to the reset
distribution (`ResetDistribution.record`): the plan-state curriculum's success estimates learn
from it, and each metrics row gets `plan_frontier` and `plan_learned` (curriculum.py).

Callbacks (all optional methods): `on_eval(episodes, policy) -> dict | None` (extra columns for
the row, e.g. the CartPole study's KL), `on_metrics(row)`, `on_eval_rollouts(episodes, result)`,
`on_plan_states(episodes, sampler)` (the plan-state curriculum at each evaluation),
`on_checkpoint(path)`, `on_cycle(trainer)`.
"""

from __future__ import annotations

import logging
import random
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
from torchrl.collectors import Collector

from leaper.envs.base import GoalEnv
from leaper.errors import ArtifactError
from leaper.learning.agent import Agent
from leaper.learning.checkpoint import POLICY_FORMAT, buffer_state, check_compatible, load_buffer_state, read_checkpoint, write_checkpoint
from leaper.learning.config import AgentConfig, TrainConfig
from leaper.learning.her import episode_boundaries, make_her_buffer
from leaper.learning.policy import Policy, PolicyNet
from leaper.learning.reset import ResetDistribution
from leaper.learning.rollouts import EvalResult, evaluate
from leaper.learning.torchrl_env import GoalEnvTorchRL

logging.getLogger("torchrl").setLevel(logging.WARNING)

COUNTERS = ("episodes", "env_steps", "updates", "cycles", "wall_s", "next_eval", "next_checkpoint", "collect_s", "update_s")


def seed_everything(seed: int) -> None:
    """One place that seeds Python, numpy's global state and torch (exploration noise, init)."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


class Trainer:
    def __init__(self, env: GoalEnv, eval_env: GoalEnv, reset_distribution: ResetDistribution,
                 agent_cfg: AgentConfig, train_cfg: TrainConfig, seed: int = 0, callbacks=(), meta: dict | None = None):
        seed_everything(seed)
        self.env, self.eval_env, self.cfg, self.seed = env, eval_env, train_cfg, seed
        self.callbacks = list(callbacks)
        self.reset_distribution = reset_distribution
        self.agent = Agent(agent_cfg, env.obs_dim, env.goal_dim, env.action_dim, env.horizon, device=train_cfg.device)
        self.buffer = make_her_buffer(env.compute_reward, agent_cfg.buffer_size, agent_cfg.batch_size, agent_cfg.her_k,
                                      agent_cfg.n_step, self.agent.gamma)
        # Its own stream for reset-source draws, independent of the envs' (seeded by the caller).
        self.tenv = GoalEnvTorchRL(env, reset_distribution, seed=np.random.SeedSequence([seed, 0x5EED]))
        self.meta = {
            "dims": [env.obs_dim, env.goal_dim, env.action_dim], "hidden": agent_cfg.hidden, "layers": agent_cfg.layers,
            "norm_clip": agent_cfg.norm_clip, "action_high": [float(a) for a in np.asarray(env.action_high)],
            "horizon": env.horizon, "gamma": self.agent.gamma, "seed": seed, "agent": asdict(agent_cfg),
            "obs_velocities": bool(getattr(env, "obs_velocities", False)), **(meta or {}),
        }
        self.counters = {"episodes": 0, "env_steps": 0, "updates": 0, "cycles": 0, "wall_s": 0.0, "next_eval": 0, "collect_s": 0.0, "update_s": 0.0,
                         "next_checkpoint": train_cfg.checkpoint_every}
        self.train_log: dict[str, float] = {}
        self.history: list[dict] = []
        rng0 = self._rng_state()  # before the collector's own first reset consumes draws
        # reset_at_each_iter: every cycle starts all envs from fresh reset-distribution draws, so a
        # cycle depends only on the RNG states at its start (what a checkpoint stores).
        self.collector = Collector(self.tenv, self.agent.policy(explore=True), frames_per_batch=env.num_envs * env.horizon,
                                   total_frames=-1, reset_at_each_iter=True, trust_policy=True,
                                   policy_device=self.agent.device, env_device="cpu", storing_device="cpu",
                                   auto_register_policy_transforms=False)
        self._set_rng_state(rng0)
        self._batches = iter(self.collector)

    # --- the loop ---------------------------------------------------------------------------
    def train(self, episodes: int | None = None, should_stop=lambda: False) -> list[dict]:
        episodes = self.cfg.episodes if episodes is None else episodes
        self.start_clock()
        while self.begin_cycle(episodes, should_stop):
            rollout = self.collect()
            t = time.perf_counter()
            out = self.agent.update_cycle(self.buffer, self.cfg.updates_per_cycle)  # agent.update: fused | torchrl
            self.agent.update_targets()
            self.end_cycle(rollout, out, time.perf_counter() - t)
        return self.history

    # The loop's steps, for `seeds.SeedBatch`, which runs several trainers' cycles with one stacked update.
    def start_clock(self) -> None:
        """wall_s counts on from the checkpoint's value (a resumed run's clock continues)."""
        self._t0 = time.perf_counter() - self.counters["wall_s"]

    def begin_cycle(self, episodes: int, should_stop=lambda: False) -> bool:
        """Evaluate if one is due (also at 0 and at the end); False when the run is over."""
        c = self.counters
        if c["episodes"] >= c["next_eval"]:
            c["wall_s"] = time.perf_counter() - self._t0
            self._evaluate_and_log()
            c["next_eval"] += self.cfg.eval_every
        return not (c["episodes"] >= episodes or should_stop())

    def collect(self):
        """One episode per env from the reset distribution, into the HER buffer and the normalisers."""
        t = time.perf_counter()
        rollout = next(self._batches)
        transitions = episode_boundaries(rollout)
        self.buffer.extend(transitions)
        self.agent.update_normalisers(transitions)
        self.counters["collect_s"] += time.perf_counter() - t
        return rollout

    def end_cycle(self, rollout, out: dict, update_s: float) -> None:
        """Count the cycle (update_s: the wall time of its gradient steps and polyak step), callbacks, checkpoint."""
        c = self.counters
        c["update_s"] += update_s
        self._count(rollout, out)
        c["wall_s"] = time.perf_counter() - self._t0
        for cb in self.callbacks:
            getattr(cb, "on_cycle", lambda t: None)(self)
        if c["episodes"] >= c["next_checkpoint"]:
            c["next_checkpoint"] += self.cfg.checkpoint_every
            if self.checkpoint_path is not None:
                self.save(self.checkpoint_path)

    def _count(self, rollout, out) -> None:
        c = self.counters
        done = rollout.get(("next", "done")).squeeze(-1)
        success = rollout.get(("next", "success")).squeeze(-1) & done
        plan = self.reset_distribution.names.index("plan") if "plan" in self.reset_distribution.names else -1
        # Episodes in the order they finished (step-major), each with the source and plan index it started from.
        order = done.T
        self.reset_distribution.record(rollout.get("reset_source")[..., 0].T[order].numpy(),
                                       rollout.get("reset_index")[..., 0].T[order].numpy(), success.T[order].numpy())
        c["episodes"] += int(done.sum())
        c["env_steps"] += rollout.numel()
        c["updates"] += self.cfg.updates_per_cycle
        c["cycles"] += 1
        log = self.train_log
        log["train_episodes"] = log.get("train_episodes", 0) + int(done.sum())
        log["train_successes"] = log.get("train_successes", 0) + int(success.sum())
        log["plan_resets"] = log.get("plan_resets", 0) + int((rollout.get("reset_source")[:, 0, 0] == plan).sum())
        log["loss_actor"], log["loss_value"] = float(out["loss_actor"].detach()), float(out["loss_value"].detach())
        log["q_mean"] = float(out["pred_value"])

    def _evaluate_and_log(self) -> None:
        c, log = self.counters, self.train_log
        result = self.evaluate(self.cfg.eval_episodes, record=self.cfg.record_rollouts)
        n = max(1, log.get("train_episodes", 0))
        row = {"episodes": c["episodes"], "env_steps": c["env_steps"], "updates": c["updates"], "wall_s": round(c["wall_s"], 3),
               "success_rate": result.success_rate, "eval_episodes": result.episodes,
               "eval_goal_distance_m": float(np.mean(result.final_goal_distance)), "eval_faults": result.faults,
               "train_success_rate": log.get("train_successes", 0) / n if log.get("train_episodes") else float("nan"),
               "plan_reset_fraction": log.get("plan_resets", 0) / n if log.get("train_episodes") else float("nan"),
               "loss_actor": log.get("loss_actor", float("nan")), "loss_value": log.get("loss_value", float("nan")),
               "q_mean": log.get("q_mean", float("nan"))}
        sampler = self.plan_sampler
        if sampler is not None:
            row["plan_frontier"] = sampler.frontier()
            row["plan_learned"] = sampler.learned()
            row["plan_states"] = len(sampler)
        policy = self.policy()
        for cb in self.callbacks:
            row.update(getattr(cb, "on_eval", lambda e, p: None)(c["episodes"], policy) or {})
        self.history.append(row)
        self.train_log = {}
        for cb in self.callbacks:
            getattr(cb, "on_eval_rollouts", lambda e, r: None)(c["episodes"], result)
            if sampler is not None:
                getattr(cb, "on_plan_states", lambda e, s: None)(c["episodes"], sampler)
            getattr(cb, "on_metrics", lambda r: None)(row)

    @property
    def plan_sampler(self):
        """The plan's reset source if it keeps per-state estimates (`curriculum.PlanStateSampler`), else None."""
        src = self.reset_distribution.source("plan")
        return src if hasattr(src, "estimates") else None

    # --- policy and evaluation --------------------------------------------------------------
    def policy(self) -> Policy:
        """The current deterministic policy (shares the agent's weights and normalisers)."""
        a = self.agent
        return Policy(PolicyNet(*a.policy_modules(), self.env.action_high), self.meta)

    def evaluate(self, episodes: int, record: int = 0) -> EvalResult:
        return evaluate(self.eval_env, self.policy().act, episodes, record)

    # --- checkpoints ------------------------------------------------------------------------
    checkpoint_path: Path | None = None

    def _rng_state(self) -> dict:
        state = {"torch": torch.get_rng_state(), "numpy": np.random.get_state()[1].tolist(), "python": list(random.getstate()[1]),
                 "reset": self.tenv.rng.bit_generator.state}
        for name, env in (("env", self.env), ("eval_env", self.eval_env)):
            if hasattr(env, "rng_state"):
                state[name] = env.rng_state()
        return state

    def _set_rng_state(self, s: dict) -> None:
        torch.set_rng_state(s["torch"])
        np.random.set_state(("MT19937", np.asarray(s["numpy"], dtype=np.uint32), 624, 0, 0.0))
        random.setstate((3, tuple(s["python"]), None))
        self.tenv.rng.bit_generator.state = s["reset"]
        for name, env in (("env", self.env), ("eval_env", self.eval_env)):
            if name in s:
                env.set_rng_state(s[name])

    def save(self, path: Path) -> Path:
        path = write_checkpoint(path, {"meta": self.meta, "agent": self.agent.checkpoint_state(), "buffer": buffer_state(self.buffer),
                                       "rng": self._rng_state(), "counters": dict(self.counters), "history": self.history,
                                       "train_log": dict(self.train_log),
                                       "plan_states": self.plan_sampler.state_dict() if self.plan_sampler is not None else None})
        for cb in self.callbacks:
            getattr(cb, "on_checkpoint", lambda p: None)(path)
        return path

    def load(self, path: Path) -> None:
        ckpt = read_checkpoint(path)
        if ckpt["format"] == POLICY_FORMAT:
            raise ArtifactError(f"{path} is a policy file (actor and normalisers only), not a training checkpoint: "
                                "continue from the run's checkpoints/last.pt or final.pt")
        check_compatible(ckpt, {k: self.meta[k] for k in ("dims", "hidden", "layers", "horizon", "env", "scene_hash") if k in self.meta}, path)
        try:
            self.agent.load_checkpoint_state(ckpt["agent"])
            load_buffer_state(self.buffer, ckpt["buffer"])
            self._set_rng_state(ckpt["rng"])
            self.counters.update({k: ckpt["counters"][k] for k in COUNTERS})
            self.history = list(ckpt["history"])
            self.train_log = dict(ckpt["train_log"])
            if self.plan_sampler is not None and ckpt.get("plan_states") is not None:
                self.plan_sampler.load_state_dict(ckpt["plan_states"])
        except (KeyError, RuntimeError, ValueError, TypeError) as exc:
            raise ArtifactError(f"checkpoint {path} is incomplete or mismatched: {str(exc).splitlines()[0]}") from None
