"""Typed schema of `conf/env/*.yaml`: the Scene (geometry and task) plus the MuJoCo physics settings.

Values live in the YAML files (each key is commented there); this module gives them types and
checks them. Lengths are metres, angles radians, poses (x, y, yaw) in the table's world frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from leaper.errors import ConfigError


@dataclass
class TableConfig:
    x_min: float = 0.0
    x_max: float = 1.0
    y_min: float = 0.0
    y_max: float = 0.8
    friction: float = 0.5


@dataclass
class HandConfig:
    start: list[float] = field(default_factory=lambda: [0.5, 0.1, 0.0])
    # Footprint as boxes in the hand frame: [centre_x, centre_y, size_x, size_y].
    boxes: list[list[float]] = field(default_factory=lambda: [[0.0, 0.0, 0.13, 0.03]])
    mass: float = 1.0
    friction: float = 0.5


@dataclass
class CubesConfig:
    size: float = 0.08
    mass: float = 0.3
    friction: float = 0.5
    target: list[float] = field(default_factory=lambda: [0.5, 0.2, 0.0])
    others: list[list[float]] = field(default_factory=list)


@dataclass
class StartNoiseConfig:
    position: float = 0.02
    yaw: float = 0.2


@dataclass
class GoalConfig:
    position: list[float] = field(default_factory=lambda: [0.5, 0.6])
    radius: float = 0.05


@dataclass
class PhysicsConfig:
    timestep: float = 0.002
    kv: list[float] = field(default_factory=lambda: [200.0, 200.0, 2.0])
    force_factor: float = 6.0
    hand_armature: float = 0.01
    hand_height: float = 0.06
    threads: int = 2


@dataclass
class RandomisationConfig:
    enabled: bool = True
    mass_std: float = 2.0
    friction_std: float = 2.0
    min_fraction: float = 0.05


@dataclass
class ObsNoiseConfig:
    enabled: bool = False
    position: float = 0.01
    yaw: float = 0.1


@dataclass
class EnvConfig:
    name: str = "env1"
    table: TableConfig = field(default_factory=TableConfig)
    hand: HandConfig = field(default_factory=HandConfig)
    cubes: CubesConfig = field(default_factory=CubesConfig)
    # Immovable obstacles: [centre_x, centre_y, size_x, size_y, yaw].
    walls: list[list[float]] = field(default_factory=list)
    start_noise: StartNoiseConfig = field(default_factory=StartNoiseConfig)
    goal: GoalConfig = field(default_factory=GoalConfig)
    horizon: int = 50
    control_dt: float = 0.1
    action_limits: list[float] = field(default_factory=lambda: [0.25, 0.25, 2.5])
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    randomisation: RandomisationConfig = field(default_factory=RandomisationConfig)
    obs_noise: ObsNoiseConfig = field(default_factory=ObsNoiseConfig)

    def validate(self) -> "EnvConfig":
        t = self.table
        if not (t.x_max > t.x_min and t.y_max > t.y_min):
            raise ConfigError(f"env.table: x_max/y_max must exceed x_min/y_min, got {t}")
        _pose("env.hand.start", self.hand.start)
        _pose("env.cubes.target", self.cubes.target)
        for i, p in enumerate(self.cubes.others):
            _pose(f"env.cubes.others[{i}]", p)
        if len(self.cubes.others) != 2:
            raise ConfigError(
                f"env.cubes.others: the scene has exactly two movable cubes besides the target, got {len(self.cubes.others)}"
            )
        for i, b in enumerate(self.hand.boxes):
            if len(b) != 4 or b[2] <= 0 or b[3] <= 0:
                raise ConfigError(f"env.hand.boxes[{i}]: expected [cx, cy, size_x>0, size_y>0], got {b}")
        for i, w in enumerate(self.walls):
            if len(w) != 5 or w[2] <= 0 or w[3] <= 0:
                raise ConfigError(f"env.walls[{i}]: expected [cx, cy, size_x>0, size_y>0, yaw], got {w}")
        if len(self.goal.position) != 2:
            raise ConfigError(f"env.goal.position: expected [x, y], got {self.goal.position}")
        _positive("env.goal.radius", self.goal.radius)
        _positive("env.cubes.size", self.cubes.size)
        _positive("env.cubes.mass", self.cubes.mass)
        _positive("env.hand.mass", self.hand.mass)
        _positive("env.control_dt", self.control_dt)
        _positive("env.physics.timestep", self.physics.timestep)
        if self.horizon < 1:
            raise ConfigError(f"env.horizon={self.horizon}: must be a positive number of control steps")
        if len(self.action_limits) != 3 or min(self.action_limits) <= 0:
            raise ConfigError(f"env.action_limits: expected three positive limits [vx, vy, wz], got {self.action_limits}")
        if len(self.physics.kv) != 3 or min(self.physics.kv) <= 0:
            raise ConfigError(f"env.physics.kv: expected three positive gains, got {self.physics.kv}")
        steps = self.control_dt / self.physics.timestep
        if abs(steps - round(steps)) > 1e-6:
            raise ConfigError(
                f"env.control_dt={self.control_dt} must be a whole number of env.physics.timestep={self.physics.timestep}"
            )
        if self.physics.threads < 1:
            raise ConfigError(f"env.physics.threads={self.physics.threads}: must be >= 1")
        r = self.randomisation
        if r.mass_std < 0 or r.friction_std < 0 or not 0 < r.min_fraction < 1:
            raise ConfigError("env.randomisation: stds must be >= 0 and min_fraction in (0, 1)")
        return self


def _pose(key: str, p) -> None:
    if len(p) != 3:
        raise ConfigError(f"{key}: expected a pose [x, y, yaw], got {list(p)}")


def _positive(key: str, v: float) -> None:
    if not v > 0:
        raise ConfigError(f"{key}={v}: must be > 0")
