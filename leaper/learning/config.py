"""Typed schemas, with their defaults, of `conf/reset/*.yaml`, `conf/agent/*.yaml` and the `train:` block of `leaper train`."""

from __future__ import annotations

from dataclasses import dataclass

from leaper.errors import ConfigError


@dataclass
class ResetConfig:
    """Mixture of initial-state sources, drawn per episode.

    The start distribution S gets the remaining probability 1 - alpha - uniform - optimal.
    """

    alpha: float = 0.5  # probability that an episode starts from a plan state (Algorithm 1); 0 = vanilla HER
    plan: str | None = None  # path to a plan.npz; None = plan with the planner config (cached by content hash) first
    uniform: float = 0.0  # probability of a uniform state U (CartPole study only)
    optimal: float = 0.0  # probability of a state of the optimal visitation distribution O (CartPole study only)
    # Which plan state a planned reset uses (leaper/learning/curriculum.py): uniform (Algorithm 1) | frontier (a
    # curriculum beyond the paper: plan states weighted by p(1-p), p their running success estimate).
    plan_sampling: str = "uniform"
    frontier_floor: float = 0.2  # frontier: share of the plan draws that stays uniform, so no plan state is ever starved
    frontier_bandwidth: float = 3.0  # frontier: Gaussian smoothing of the success estimates over neighbouring plan states
    frontier_memory: float = 500.0  # frontier: forgetting; counts decay by 1 - 1/memory per episode from the plan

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
    """DDPG + HER with the hyperparameters of OpenAI baselines' HER, which the paper follows (except action_l2)."""

    hidden: int = 256  # units per hidden layer of actor and critic
    layers: int = 3  # hidden layers
    # Adam learning rates. The paper states 0.01; baselines' HER (whose defaults the paper says it kept) uses 0.001,
    # and so do we: a minimal DDPG+HER calibration run learned Env 1 with it.
    lr_actor: float = 1e-3
    lr_critic: float = 1e-3
    batch_size: int = 256  # transitions per gradient update
    gamma: float | None = None  # discount; None (null) = 1 - 1/T with T the horizon (baselines' HER)
    polyak: float = 0.95  # target networks: theta' <- polyak * theta' + (1 - polyak) * theta, once per cycle
    # Weight of the actor's action-L2 penalty (on normalised actions). Baselines' 1.0 makes the policy creep when
    # goals are ~1 m away: Env 2 learned only with 0.05, and Env 1 faster (docs/commands/train.md, "The action penalty").
    action_l2: float = 0.05
    noise_std: float = 0.2  # Gaussian exploration noise on the normalised action
    random_eps: float = 0.3  # probability of a uniformly random action
    her_k: int = 4  # HER replay goals per real goal: her_ratio = 1 - 1/(1 + k) = 0.8
    norm_clip: float = 5.0  # normalised observations and goals are clipped to +- norm_clip
    buffer_size: int = 1_000_000  # replay capacity in transitions
    # Beyond the paper: n-step returns for the critic. A sampled transition's target becomes
    # r_t + gamma r_t+1 + ... + gamma^(m-1) r_t+m-1 + gamma^m Q'(s_t+m), all rewards for its (relabelled) goal,
    # m = min(n_step, steps to its episode's end); 1 = the paper's one-step DDPG target. Uncorrected for
    # off-policy actions (as in Ape-X / R2D2's n-step DDPG variants): it trades bias for faster credit
    # assignment along long plans (Env 3's 150 steps). leaper.learning.her.NStepHERReplayBuffer.
    n_step: int = 1
    # How the cycle's gradient steps run, the same algorithm either way: fused = one HER sample per cycle and a
    # hand-written backward without autograd (ddpg.FusedHERDDPGUpdate, tested to give HERDDPGLoss's parameters);
    # torchrl = TorchRL's HERDDPGLoss + autograd, one call per update (the reference the fused path is tested against).
    update: str = "fused"
    # fused only: torch.compile each step's gradient math (inductor). Same numbers (tested), but only +7 % updates
    # per CPU second here, after a first compile of ~3 minutes.
    compile: bool = False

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
        if self.n_step < 1:
            raise ConfigError(f"agent.n_step={self.n_step}: must be >= 1 (1 = the paper's one-step target)")
        if self.update not in ("fused", "torchrl"):
            raise ConfigError(f"agent.update={self.update}: must be fused or torchrl")
        return self


@dataclass
class TrainConfig:
    episodes: int = 5000  # training episodes in total
    num_envs: int = 2  # environments stepped as a batch: each cycle plays one episode in each
    # Gradient steps (batch agent.batch_size) per cycle: baselines' HER, 40 per 2 episodes (num_envs=4 halves
    # the updates per episode: ~1.6x faster, ~2x the episodes; docs/commands/train.md).
    updates_per_cycle: int = 40
    eval_every: int = 100  # evaluate the deterministic policy every this many training episodes (a metrics.csv row)
    eval_episodes: int = 20  # episodes per periodic evaluation (from S, randomised physics)
    eval_num_envs: int = 20  # evaluation environments stepped as a batch
    final_eval_episodes: int = 100  # episodes of the final evaluation written to eval.json
    final_eval_seed: int = 1000  # its seed: leaper eval's default, so `leaper eval` of the run repeats the same episodes
    checkpoint_every: int = 500  # write checkpoints/last.pt every this many episodes (and on Ctrl-C)
    record_rollouts: int = 3  # evaluation rollouts drawn top-down in train.rrd at every evaluation
    torch_threads: int = 2  # torch intra-op threads (2 = both cores of a CI-like machine; 1 when runs share a machine)
    device: str = "cpu"  # where the networks update: cpu | cuda (| cuda:N); envs, replay buffer and evaluation stay on the host
    # With seeds=[...], how the seeds' gradient steps run (leaper/learning/seeds.py): auto (stacked on CUDA, threads on a
    # CPU) | stacked (one vmapped update of all seeds) | threads (each seed's own update, torch_threads at a time, overlapping
    # the next seed's collection) | sequential (in turn). The same numbers, float rounding aside.
    seed_update: str = "auto"
    resume: bool = False  # continue the run in this run folder (hydra.run.dir=<it>) from checkpoints/last.pt
    resume_from: str | None = None  # or continue from this checkpoint file / run folder (its final or last checkpoint)
    # A job that finds checkpoints/last.pt in its own run folder (a preempted Slurm job requeued by submitit, a
    # relaunched sweep job) continues from it instead of starting over.
    auto_resume: bool = True
    export_onnx: bool = True  # write policy.onnx (normalisers + actor) at the end

    def validate(self) -> "TrainConfig":
        for key in ("episodes", "num_envs", "updates_per_cycle", "eval_every", "eval_episodes", "eval_num_envs",
                    "final_eval_episodes", "checkpoint_every", "torch_threads"):
            if getattr(self, key) < 1:
                raise ConfigError(f"train.{key}={getattr(self, key)}: must be a positive integer")
        if self.device.split(":")[0] not in ("cpu", "cuda"):
            raise ConfigError(f"train.device={self.device}: must be cpu or cuda (or cuda:N)")
        if self.seed_update not in ("auto", "stacked", "threads", "sequential"):
            raise ConfigError(f"train.seed_update={self.seed_update}: must be auto, stacked, threads or sequential")
        if self.record_rollouts < 0:
            raise ConfigError(f"train.record_rollouts={self.record_rollouts}: must be >= 0")
        return self
