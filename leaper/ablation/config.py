"""Typed schema of the `ablate:` block of `conf/ablate.yaml` (the CartPole study)."""

from __future__ import annotations

from dataclasses import dataclass, field

from leaper.errors import ConfigError

PANELS = ("b", "c", "d")


@dataclass
class AblationConfig:
    panels: list[str] = field(default_factory=lambda: ["b", "c", "d"])
    ratios: list[float] = field(default_factory=lambda: [0.0, 0.25, 0.5, 0.75, 1.0])
    seeds: int = 3
    episodes: int = 300
    eval_every: int = 25
    eval_episodes: int = 20

    def validate(self) -> "AblationConfig":
        bad = [p for p in self.panels if p not in PANELS]
        if bad or not self.panels:
            raise ConfigError(f"ablate.panels={self.panels}: each must be one of {', '.join(PANELS)}")
        if any(not 0 <= r <= 1 for r in self.ratios) or not self.ratios:
            raise ConfigError(f"ablate.ratios={self.ratios}: each must be in [0, 1]")
        for key in ("seeds", "episodes", "eval_every", "eval_episodes"):
            if getattr(self, key) < 1:
                raise ConfigError(f"ablate.{key}={getattr(self, key)}: must be a positive integer")
        return self
