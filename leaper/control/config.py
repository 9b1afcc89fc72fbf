"""Typed schemas of `conf/controller/*.yaml` and the `eval:` block of `conf/eval.yaml`."""

from __future__ import annotations

from dataclasses import dataclass

from leaper.errors import ConfigError

CONTROLLERS = ("policy", "open_loop", "ilqr")


@dataclass
class ControllerConfig:
    name: str = "policy"
    # iLQR (used when name == "ilqr")
    iterations: int = 30
    tol: float = 1e-4
    fd_eps: float = 1e-6

    def validate(self) -> "ControllerConfig":
        if self.name not in CONTROLLERS:
            raise ConfigError(f"controller={self.name!r}: must be one of {', '.join(CONTROLLERS)}")
        if self.iterations < 1:
            raise ConfigError(f"controller.iterations={self.iterations}: must be >= 1")
        return self


@dataclass
class EvalConfig:
    episodes: int = 100
    num_envs: int = 8
    randomise: bool = True
    obs_noise: bool = False
    action_delay: int = 0

    def validate(self) -> "EvalConfig":
        if self.episodes < 1:
            raise ConfigError(f"eval.episodes={self.episodes}: must be a positive integer")
        if self.num_envs < 1:
            raise ConfigError(f"eval.num_envs={self.num_envs}: must be a positive integer")
        if self.action_delay < 0:
            raise ConfigError(f"eval.action_delay={self.action_delay}: must be >= 0 control steps")
        return self
