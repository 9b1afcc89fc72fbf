"""Typed schema, with its defaults, of the `ablate:` block of `leaper ablate` (the CartPole study)."""

from __future__ import annotations

from dataclasses import dataclass, field

from leaper.errors import ConfigError

PANELS = ("b", "c", "d")
KL_ESTIMATORS = ("histogram", "knn")


@dataclass
class OptimalPolicyConfig:
    """pi* = iLQR from x_I to (x_G, 0, 0, 0); O = the states of its rollouts from S (`ablate.optimal`)."""

    q_running: list[float] = field(default_factory=lambda: [1.0, 0.1, 1.0, 0.1])  # per-step weights on (x - x_G, x_dot, theta, theta_dot)
    q_final: list[float] = field(default_factory=lambda: [1000.0, 100.0, 1000.0, 100.0])  # final-state weights: at x_G, at rest, pole up
    r: float = 0.001  # cost weight on force^2 (N^-2)
    iterations: int = 100  # maximum iLQR iterations
    tol: float = 1e-6  # iLQR stops when the relative cost decrease falls below this
    rollouts: int = 500  # pi* rollouts from S whose states form O
    seed: int = 0  # seed of those S draws and of the KL reference sample (fixed across training seeds)

    def validate(self) -> "OptimalPolicyConfig":
        for key in ("q_running", "q_final"):
            v = getattr(self, key)
            if len(v) != 4 or min(v) < 0:
                raise ConfigError(f"ablate.optimal.{key}={v}: expected 4 weights >= 0 (x, x_dot, theta, theta_dot)")
        if not self.r > 0:
            raise ConfigError(f"ablate.optimal.r={self.r}: must be > 0 (iLQR needs a positive control cost)")
        if self.iterations < 1 or self.rollouts < 1 or not self.tol > 0:
            raise ConfigError("ablate.optimal: iterations and rollouts must be >= 1 and tol > 0")
        return self


@dataclass
class AblationConfig:
    """Lambda^{A=a}_{B,C}: P(A) = a, P(B) = (1 - a) r, P(C) = (1 - a)(1 - r), with r swept per panel."""

    panels: list[str] = field(default_factory=lambda: ["b", "c", "d"])  # b: Lambda^{O=0}_{U,S}, c: Lambda^{U=0}_{O,S}, d: Lambda^{S=0.5}_{O,U}
    ratios: list[float] = field(default_factory=lambda: [0.0, 0.25, 0.5, 1.0])  # r swept in each panel: the share of B (U in b, O in c, d)
    seeds: int = 3  # training seeds per setting: seed, seed+1, ..., seed+seeds-1
    # One setting only (for Hydra multirun: one job per panel, ratio and seed); null = the panels x ratios grid.
    panel: str | None = None
    ratio: float | None = None
    episodes: int = 600  # training episodes per setting and seed (the O-rich mixtures reached 1.0 by 300-550, seed 0)
    # CartPoles stepped as a batch during training: episodes per collection round, after each of which the target
    # networks move once (agent.polyak). 8 per round (with polyak 0.95) left Q at -1..-3 instead of ~-30 after 800
    # episodes and nothing learned; 1 per round learned (docs/commands/ablate.md).
    num_envs: int = 1
    updates_per_cycle: int = 20  # gradient updates after each collection round: 20 per episode, as baselines' 40 per 2
    eval_every: int = 25  # KL and success rate are measured every this many training episodes (and at 0)
    eval_episodes: int = 200  # rollouts of the deterministic policy from S per measurement (success rate; one KL sample each)
    kl_estimator: str = "histogram"  # KL(rho_pi || O) estimator: histogram (binned, smoothed) | knn (Wang, Kulkarni & Verdu 2009)
    kl_bins: int = 8  # histogram: bins per state axis over the state bounds (+1 overflow bin at each end)
    kl_smoothing: float = 0.01  # histogram: pseudo-count added to every bin of O (keeps the KL finite)
    kl_k: int = 1  # knn: k of the k-nearest-neighbour estimator
    kl_reference: int = 2000  # knn: i.i.d. states of O that every estimate compares against
    workers: int = 2  # trainings run in parallel processes (one torch thread each)
    collect: str | None = None  # a multirun folder: merge its jobs' ablation.csv into figures, train nothing
    optimal: OptimalPolicyConfig = field(default_factory=OptimalPolicyConfig)

    def validate(self) -> "AblationConfig":
        bad = [p for p in self.panels if p not in PANELS]
        if bad or not self.panels:
            raise ConfigError(f"ablate.panels={self.panels}: each must be one of {', '.join(PANELS)}")
        if any(not 0 <= r <= 1 for r in self.ratios) or not self.ratios:
            raise ConfigError(f"ablate.ratios={self.ratios}: each must be in [0, 1]")
        if self.panel is not None and self.panel not in PANELS:
            raise ConfigError(f"ablate.panel={self.panel!r}: must be one of {', '.join(PANELS)} (or null for all panels)")
        if self.ratio is not None and not 0 <= self.ratio <= 1:
            raise ConfigError(f"ablate.ratio={self.ratio}: must be in [0, 1] (or null for all ratios)")
        if (self.panel is None) != (self.ratio is None):
            raise ConfigError("ablate.panel and ablate.ratio select one setting together: give both or neither")
        for key in ("seeds", "episodes", "num_envs", "updates_per_cycle", "eval_every", "eval_episodes", "kl_k", "kl_reference", "workers"):
            if getattr(self, key) < 1:
                raise ConfigError(f"ablate.{key}={getattr(self, key)}: must be a positive integer")
        if self.kl_estimator not in KL_ESTIMATORS:
            raise ConfigError(f"ablate.kl_estimator={self.kl_estimator!r}: must be one of {', '.join(KL_ESTIMATORS)}")
        if self.kl_bins < 1 or not self.kl_smoothing > 0:
            raise ConfigError(f"ablate.kl_bins={self.kl_bins}, ablate.kl_smoothing={self.kl_smoothing}: need bins >= 1 and smoothing > 0")
        if self.eval_episodes <= self.kl_k:
            raise ConfigError(f"ablate.eval_episodes={self.eval_episodes}: must exceed ablate.kl_k={self.kl_k} (KL samples)")
        if self.kl_reference < self.kl_k:
            raise ConfigError(f"ablate.kl_reference={self.kl_reference}: must be >= ablate.kl_k={self.kl_k}")
        return self

    def settings(self) -> list[tuple[str, float]]:
        """The (panel, ratio) pairs this run trains: one, or the panels x ratios grid."""
        if self.panel is not None:
            return [(self.panel, float(self.ratio))]
        return [(p, float(r)) for p in self.panels for r in self.ratios]
