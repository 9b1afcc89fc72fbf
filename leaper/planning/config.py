"""Typed schema of `conf/planner/*.yaml` (PC-RRT settings); every key is commented in the YAML."""

from __future__ import annotations

from dataclasses import dataclass

from leaper.errors import ConfigError

CONTACT_MODELS = ("quasistatic", "weld", "dynamic")
ALGORITHMS = ("rrt", "kpiece", "est", "syclop_rrt", "syclop_est")


@dataclass
class PlannerConfig:
    contact: str = "quasistatic"
    algorithm: str = "rrt"
    time_limit: float = 60.0
    goal_bias: float = 0.05
    goal_fraction: float = 0.5
    clearance: float = 0.02
    shortcut: bool = True
    min_control_steps: int = 1
    max_control_steps: int = 10
    substeps: int = 10
    target_weight: float = 10.0
    cell_target: float = 0.04
    cell_hand: float = 0.08
    syclop_grid: int = 10
    progress_period: float = 1.0
    attempts: int = 1

    def validate(self) -> "PlannerConfig":
        if self.contact not in CONTACT_MODELS:
            raise ConfigError(f"planner.contact={self.contact!r}: must be one of {', '.join(CONTACT_MODELS)}")
        if self.algorithm not in ALGORITHMS:
            raise ConfigError(f"planner.algorithm={self.algorithm!r}: must be one of {', '.join(ALGORITHMS)}")
        if not self.time_limit > 0:
            raise ConfigError(f"planner.time_limit={self.time_limit}: must be > 0 seconds")
        if not 0 <= self.goal_bias <= 1:
            raise ConfigError(f"planner.goal_bias={self.goal_bias}: must be in [0, 1]")
        if not 0 < self.goal_fraction <= 1:
            raise ConfigError(f"planner.goal_fraction={self.goal_fraction}: must be in (0, 1] (a fraction of env.goal.radius)")
        if not 0 <= self.clearance < 0.5:
            raise ConfigError(f"planner.clearance={self.clearance}: must be a distance in metres in [0, 0.5) (0 = touching walls allowed)")
        if not 1 <= self.min_control_steps <= self.max_control_steps:
            raise ConfigError("planner.min_control_steps must be >= 1 and <= planner.max_control_steps")
        if self.substeps < 1:
            raise ConfigError(f"planner.substeps={self.substeps}: must be >= 1")
        if not self.target_weight > 0:
            raise ConfigError(f"planner.target_weight={self.target_weight}: must be > 0")
        if not (self.cell_target > 0 and self.cell_hand > 0):
            raise ConfigError("planner.cell_target and planner.cell_hand must be > 0 metres")
        if self.syclop_grid < 1:
            raise ConfigError(f"planner.syclop_grid={self.syclop_grid}: must be >= 1 cells per side")
        if not self.progress_period > 0:
            raise ConfigError(f"planner.progress_period={self.progress_period}: must be > 0 seconds")
        if self.attempts < 1:
            raise ConfigError(f"planner.attempts={self.attempts}: must be >= 1 searches (the shortest solved plan is kept)")
        return self
