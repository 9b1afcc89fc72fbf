"""One learning curve of the study: the project's DDPG+HER trained on CartPole from one reset mixture.

The learner is `leaper.learning.trainer.Trainer`, the same as `leaper train`'s; only its reset
distribution differs: `ResetDistribution` over start S, uniform U and optimal O with the mixture's
weights (`leaper.ablation.mixtures`). At every evaluation point the trainer measures the success
rate from S; the `on_eval` callback adds KL(rho_pi || O) from its own rollouts from S.
"""

from __future__ import annotations

import numpy as np

from leaper.ablation.config import AblationConfig
from leaper.ablation.distributions import OptimalStates
from leaper.ablation.evaluation import KLReference, evaluate
from leaper.envs.cartpole import CartPoleConfig, CartPoleEnv
from leaper.learning.config import AgentConfig, TrainConfig
from leaper.learning.reset import OPTIMAL, START, UNIFORM, ResetDistribution


class KLCallback:
    """Trainer callback: KL(rho_pi || O) of the current deterministic policy at every evaluation point."""

    def __init__(self, env_cfg: CartPoleConfig, reference: KLReference, episodes: int, seed: int):
        self.env_cfg, self.reference, self.episodes = env_cfg, reference, episodes
        self.rng = np.random.default_rng([seed, 1])  # its own stream: KL draws never shift training's

    def on_eval(self, episodes: int, policy) -> dict:
        act = lambda obs: policy.act(obs["observation"], obs["desired_goal"])  # noqa: E731
        point = evaluate(act, self.env_cfg, self.reference, self.rng, self.episodes)
        return {"kl": point["kl"], "kl_success_rate": point["success_rate"]}


def reset_mixture(env: CartPoleEnv, optimal: OptimalStates, weights: dict[str, float]) -> ResetDistribution:
    """The study's ResetDistribution: S, U and O with the given weights."""
    sources = {START: env.sample_start, UNIFORM: env.sample_uniform, OPTIMAL: optimal.sample}
    return ResetDistribution({k: v for k, v in sources.items() if weights[k] > 0}, {k: w for k, w in weights.items() if w > 0})


def train_config(cfg: AblationConfig) -> TrainConfig:
    """The trainer's config for one curve: the study's budget, no checkpoints, evaluation on S."""
    return TrainConfig(episodes=cfg.episodes, num_envs=cfg.num_envs, eval_every=cfg.eval_every,
                       eval_episodes=cfg.eval_episodes, final_eval_episodes=cfg.eval_episodes,
                       checkpoint_every=cfg.episodes + 1, updates_per_cycle=cfg.updates_per_cycle,
                       record_rollouts=0, torch_threads=1, export_onnx=False)


def train_mixture(weights: dict[str, float], seed: int, env_cfg: CartPoleConfig, agent_cfg: AgentConfig,
                  cfg: AblationConfig, optimal_trajectories: np.ndarray, reference: KLReference) -> list[dict]:
    """Train from the mixture `weights`; returns the learning curve (one dict per evaluation point)."""
    from leaper.learning.trainer import Trainer

    optimal = OptimalStates(optimal_trajectories, success=np.ones(len(optimal_trajectories), dtype=bool))
    env = CartPoleEnv(env_cfg, num_envs=cfg.num_envs, seed=seed)
    eval_env = CartPoleEnv(env_cfg, num_envs=cfg.eval_episodes, seed=seed + 1_000_003)  # S draws unlike training's
    kl = KLCallback(env_cfg, reference, cfg.eval_episodes, seed)
    trainer = Trainer(env, eval_env, reset_mixture(env, optimal, weights), agent_cfg, train_config(cfg), seed=seed,
                      callbacks=[kl], meta={"env": "cartpole"})
    history = trainer.train()
    return [{k: row[k] for k in ("episodes", "env_steps", "updates", "wall_s", "success_rate", "kl", "kl_success_rate")}
            for row in history]
