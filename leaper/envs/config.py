"""Typed schema of a scene, `conf/env/*.yaml`: the Scene (geometry and task) plus the MuJoCo physics settings.

The defaults below are the base scene that every scene file extends (its defaults list names
`base_scene`, registered with Hydra's ConfigStore in leaper/config.py): the paper's table, hand,
cubes, start noise, 10 Hz control, action limits, physics and randomisation. A scene file sets what
is its own: `name`, `cubes.others`, `goal.position` (mandatory, `???` here) and usually `walls`.
Lengths are metres, angles radians, poses [x, y, yaw] in the table's world frame (x to the right,
y away from the robot).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from omegaconf import MISSING

from leaper.errors import ConfigError


@dataclass
class TableConfig:
    """Table top, also the planner's state-space bounds: bodies' centres stay inside."""

    x_min: float = 0.0
    x_max: float = 1.0
    y_min: float = 0.0
    y_max: float = 0.8
    friction: float = 0.5  # nominal sliding friction of the table surface


@dataclass
class HandConfig:
    """BarrettHand-like footprint on an SE(2) base (slide x, slide y, hinge yaw)."""

    start: list[float] = field(default_factory=lambda: [0.5, 0.08, 0.0])  # x_I of the hand; at yaw 0 the fingers point to +y
    # Footprint boxes in the hand frame, [centre_x, centre_y, size_x, size_y]: a 13 x 3 cm palm and two
    # 2 x 3.5 cm fingers, which make a 9 cm wide, 3.5 cm deep cradle.
    boxes: list[list[Any]] = field(default_factory=lambda: [[0.0, 0.0, 0.13, 0.03], [-0.055, 0.0325, 0.02, 0.035],
                                                              [0.055, 0.0325, 0.02, 0.035]])
    mass: float = 1.0  # kg (velocity-servoed, so mass matters little)
    friction: float = 0.5  # nominal friction of the hand's surfaces


@dataclass
class CubesConfig:
    """The target (green) and the two movable cubes (blue)."""

    size: float = 0.08  # side length, 8 cm as in the paper
    mass: float = 0.3  # nominal mass, kg
    friction: float = 0.5  # nominal friction
    target: list[float] = field(default_factory=lambda: [0.5, 0.2, 0.0])  # x_I of the target, in front of the hand
    others: list[list[Any]] = MISSING  # x_I of cube 2 and cube 3: the scene file places them (near the path)


@dataclass
class StartNoiseConfig:
    """The test-time start distribution S: x_I plus uniform noise on every body (redrawn while bodies overlap)."""

    position: float = 0.02  # +- metres on x and y
    yaw: float = 0.2  # +- radians


@dataclass
class GoalConfig:
    position: list[float] = MISSING  # x_G of the target, [x, y]: the scene file sets it
    radius: float = 0.05  # goal disc radius (success and reward 0 inside)


@dataclass
class PhysicsConfig:
    """MuJoCo model settings (not part of the scene as the planner sees it: changing them never replans)."""

    timestep: float = 0.002  # simulation step; control_dt / timestep = 50 substeps per control
    kv: list[float] = field(default_factory=lambda: [200.0, 200.0, 2.0])  # velocity-actuator gains of the hand's x, y, yaw
    force_factor: float = 6.0  # actuator force range = force_factor * kv * action limit (clamping makes yaw oscillate)
    hand_armature: float = 0.01  # joint armature of the hand: keeps the yaw servo stable
    hand_height: float = 0.06  # height of the hand's boxes, which float 2 mm above the table
    threads: int = 2  # worker threads that step a batch of environments (1 when two runs share two cores)


@dataclass
class RandomisationConfig:
    """Per-episode domain randomisation (the paper's appendix), seeded. docs/scenes.md gives the law's real mean/median."""

    enabled: bool = True  # false = nominal physics in every episode
    mass_std: float = 2.0  # mass of movable bodies ~ Normal(nominal, mass_std * nominal)
    friction_std: float = 2.0  # friction of all bodies ~ Normal(nominal, friction_std * nominal)
    min_fraction: float = 0.05  # a draw below min_fraction * nominal is invalid and redrawn


@dataclass
class ObsNoiseConfig:
    """Optional observation noise (the paper's real-robot training)."""

    enabled: bool = False
    position: float = 0.01  # uniform +- metres on every body's x, y
    yaw: float = 0.1  # uniform +- radians on every body's yaw


@dataclass
class EnvConfig:
    name: str = MISSING  # scene name, stored in plans, checkpoints and eval.json
    table: TableConfig = field(default_factory=TableConfig)
    hand: HandConfig = field(default_factory=HandConfig)
    cubes: CubesConfig = field(default_factory=CubesConfig)
    walls: list[list[Any]] = field(default_factory=list)  # immovable obstacles [centre_x, centre_y, size_x, size_y, yaw]
    start_noise: StartNoiseConfig = field(default_factory=StartNoiseConfig)
    goal: GoalConfig = field(default_factory=GoalConfig)
    horizon: int = 50  # control steps per episode (50 in Env 1 and 2, 150 in Env 3)
    control_dt: float = 0.1  # seconds per control step: the policy acts at 10 Hz
    action_limits: list[float] = field(default_factory=lambda: [0.25, 0.25, 2.5])  # |vx| m/s, |vy| m/s, |wz| rad/s (the paper's)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    randomisation: RandomisationConfig = field(default_factory=RandomisationConfig)
    obs_noise: ObsNoiseConfig = field(default_factory=ObsNoiseConfig)
    # Beyond the paper (its observation is the 16-d poses): true adds every body's velocity (vx, vy, wz; world frame,
    # noise-free) for a 28-d observation, so a policy can see a cube still sliding. A policy is trained and evaluated
    # with one setting: `leaper eval` refuses a checkpoint of the other.
    obs_velocities: bool = False

    def validate(self) -> "EnvConfig":
        t = self.table
        if not (t.x_max > t.x_min and t.y_max > t.y_min):
            raise ConfigError(f"env.table: x_max/y_max must exceed x_min/y_min, got {t}")
        # Rows of numbers are typed list[list[Any]] because OmegaConf refuses an int in a merged
        # list[list[float]] (omegaconf#1054, open in 2.3: `[0.3, 0.4, 0]` in a scene file would fail);
        # their numbers are checked and made floats here instead.
        self.hand.boxes = _rows("env.hand.boxes", self.hand.boxes)
        self.cubes.others = _rows("env.cubes.others", self.cubes.others)
        self.walls = _rows("env.walls", self.walls)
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


def _rows(key: str, rows) -> list[list[float]]:
    """A list of rows of real numbers as floats; anything else refused in one line naming the row."""
    out = []
    for i, row in enumerate(rows):
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in row):
            raise ConfigError(f"{key}[{i}]: expected numbers, got {list(row)}")
        out.append([float(v) for v in row])
    return out


def _pose(key: str, p) -> None:
    if len(p) != 3:
        raise ConfigError(f"{key}: expected a pose [x, y, yaw], got {list(p)}")


def _positive(key: str, v: float) -> None:
    if not v > 0:
        raise ConfigError(f"{key}={v}: must be > 0")
