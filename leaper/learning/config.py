"""Typed schemas of `conf/reset/*.yaml`, `conf/agent/*.yaml` and the `train:` block of `conf/train.yaml`."""

from __future__ import annotations

from dataclasses import dataclass

from leaper.errors import ConfigError


@dataclass
class ResetConfig:
    """Mixture of initial-state sources, drawn per episode.

    The start distribution S gets the remaining probability 1 - alpha - uniform - optimal.
    """

    alpha: float = 0.5  # probability of a plan state (Algorithm 1); 0 = vanilla HER
    plan: str | None = None  # path to a plan.npz; None = plan (or reuse the cached plan) before training
    uniform: float = 0.0  # probability of a uniform state U (CartPole study)
    optimal: float = 0.0  # probability of a state of the optimal visitation distribution O (CartPole study)
    # Which plan state a planned reset uses (leaper/learning/curriculum.py): uniform (Algorithm 1) or frontier.
    plan_sampling: str = "uniform"
    frontier_floor: float = 0.2  # frontier: share of the plan draws that stays uniform over all states
    frontier_bandwidth: float = 3.0  # frontier: Gaussian smoothing of the success estimates, in plan states
    frontier_memory: float = 500.0  # forgetting of the estimates: 1 - 1/memory per plan episode

    def validate(self) -> "ResetConfig":
        from leaper.learning.curriculum import PLAN_SAMPLING

        if self.plan_sampling not in PLAN_SAMPLING:
            raise ConfigError(f"reset.plan_sampling={self.plan_sampling!r}: must be one of {', '.join(PLAN_SAMPLING)}")
        if not 0 < self.frontier_floor <= 1:
            raise ConfigError(f"reset.frontier_floor={self.frontier_floor}: must be in (0, 1] (0 would starve plan states)")
        if self.frontier_bandwidth < 0:
            raise ConfigError(f"reset.frontier_bandwidth={self.frontier_bandwidth}: must be >= 0 plan states")
        if not self.frontier_memory >= 1:
            raise ConfigError(f"reset.frontier_memory={self.frontier_memory}: must be >= 1 episodes")
        for key in ("alpha", "uniform", "optimal"):
            v = getattr(self, key)
            if not 0.0 <= v <= 1.0:
                raise ConfigError(f"reset.{key}={v}: must be a probability in [0, 1]")
        total = self.alpha + self.uniform + self.optimal
        if total > 1.0 + 1e-9:
            raise ConfigError(
                f"reset.alpha + reset.uniform + reset.optimal = {total:g}: must be <= 1 (the rest is the start distribution S)"
            )
        return self


@dataclass
class AgentConfig:
    hidden: int = 256
    layers: int = 3
    lr_actor: float = 1e-3
    lr_critic: float = 1e-3
    batch_size: int = 256
    gamma: float | None = None  # None = 1 - 1/T (T = horizon)
    polyak: float = 0.95
    action_l2: float = 0.05  # baselines: 1.0 (README "The action penalty")
    noise_std: float = 0.2
    random_eps: float = 0.3
    her_k: int = 4
    norm_clip: float = 5.0
    buffer_size: int = 1_000_000
    # fused: the cycle's updates in one call without autograd (ddpg.FusedHERDDPGUpdate); torchrl: HERDDPGLoss
    # with autograd, one call per update (the reference the fused path is tested against). Same algorithm.
    update: str = "fused"
    compile: bool = False  # fused only: torch.compile each step's math (+7 % here, after a first compile of minutes)

    def validate(self) -> "AgentConfig":
        for key in ("hidden", "layers", "batch_size", "buffer_size"):
            if getattr(self, key) < 1:
                raise ConfigError(f"agent.{key}={getattr(self, key)}: must be >= 1")
        for key in ("lr_actor", "lr_critic"):
            if not getattr(self, key) > 0:
                raise ConfigError(f"agent.{key}={getattr(self, key)}: must be > 0")
        if self.gamma is not None and not 0 < self.gamma < 1:
            raise ConfigError(f"agent.gamma={self.gamma}: must be in (0, 1), or null for 1 - 1/T")
        for key in ("polyak", "random_eps"):
            if not 0 <= getattr(self, key) <= 1:
                raise ConfigError(f"agent.{key}={getattr(self, key)}: must be in [0, 1]")
        if self.her_k < 0:
            raise ConfigError(f"agent.her_k={self.her_k}: must be >= 0")
        if self.update not in ("fused", "torchrl"):
            raise ConfigError(f"agent.update={self.update}: must be fused or torchrl")
        return self


@dataclass
class TrainConfig:
    episodes: int = 5000
    num_envs: int = 2
    updates_per_cycle: int = 40
    eval_every: int = 100
    eval_episodes: int = 20
    eval_num_envs: int = 20
    final_eval_episodes: int = 100
    final_eval_seed: int = 1000  # leaper eval's default seed: the final eval.json is what `leaper eval` of the run gives
    checkpoint_every: int = 500
    record_rollouts: int = 3
    torch_threads: int = 2
    device: str = "cpu"  # where the networks live and update: cpu | cuda (| cuda:N); envs and replay stay on the host
    resume: bool = False
    resume_from: str | None = None
    # A job that finds checkpoints/last.pt in its own run folder (a preempted Slurm job requeued by
    # submitit, a relaunched sweep job) continues from it instead of starting over.
    auto_resume: bool = True
    export_onnx: bool = True

    def validate(self) -> "TrainConfig":
        for key in ("episodes", "num_envs", "updates_per_cycle", "eval_every", "eval_episodes", "eval_num_envs",
                    "final_eval_episodes", "checkpoint_every", "torch_threads"):
            if getattr(self, key) < 1:
                raise ConfigError(f"train.{key}={getattr(self, key)}: must be a positive integer")
        if self.device.split(":")[0] not in ("cpu", "cuda"):
            raise ConfigError(f"train.device={self.device}: must be cpu or cuda (or cuda:N)")
        if self.record_rollouts < 0:
            raise ConfigError(f"train.record_rollouts={self.record_rollouts}: must be >= 0")
        return self
