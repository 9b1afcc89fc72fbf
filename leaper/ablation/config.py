"""Typed schema of the `ablate:` block of `conf/ablate.yaml` (the CartPole study); values are commented there."""

from __future__ import annotations

from dataclasses import dataclass, field

from leaper.errors import ConfigError

PANELS = ("b", "c", "d")
KL_ESTIMATORS = ("histogram", "knn")


@dataclass
class OptimalPolicyConfig:
    """iLQR cost weights for pi* and the number of its rollouts from S that form O (`ablate.optimal`)."""

    q_running: list[float] = field(default_factory=lambda: [1.0, 0.1, 1.0, 0.1])
    q_final: list[float] = field(default_factory=lambda: [1000.0, 100.0, 1000.0, 100.0])
    r: float = 0.001
    iterations: int = 100
    tol: float = 1e-6
    rollouts: int = 500
    seed: int = 0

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
    panels: list[str] = field(default_factory=lambda: ["b", "c", "d"])
    ratios: list[float] = field(default_factory=lambda: [0.0, 0.25, 0.5, 1.0])
    seeds: int = 3
    # One setting only (for Hydra multirun: one job per panel, ratio and seed); null = the panels x ratios grid.
    panel: str | None = None
    ratio: float | None = None
    episodes: int = 300
    num_envs: int = 8
    updates_per_cycle: int = 160
    eval_every: int = 25
    eval_episodes: int = 200
    kl_estimator: str = "histogram"
    kl_bins: int = 8
    kl_smoothing: float = 0.01
    kl_k: int = 1
    kl_reference: int = 2000
    workers: int = 2
    collect: str | None = None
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
