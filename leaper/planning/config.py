"""Typed schema of `conf/planner/*.yaml`: PC-RRT settings and their defaults (`base_planner` in the ConfigStore)."""

from __future__ import annotations

from dataclasses import dataclass

from leaper.errors import ConfigError

CONTACT_MODELS = ("quasistatic", "weld", "dynamic")
ALGORITHMS = ("rrt", "kpiece", "est", "syclop_rrt", "syclop_est")
SELECTIONS = ("steps", "progress", "executable")


@dataclass
class PlannerConfig:
    """PC-RRT: kinodynamic planning in OMPL whose propagation pushes the objects in a 2-D pymunk model."""

    contact: str = "quasistatic"  # quasistatic (the paper's) | weld (relaxed: target welded to the hand at first contact) | dynamic
    algorithm: str = "rrt"  # OMPL control planner: rrt (the paper's) | kpiece (KPIECE1) | est | syclop_rrt | syclop_est
    time_limit: float = 60.0  # seconds of search before giving up (exit code 3, no plan.npz); not part of the plan cache key
    goal_bias: float = 0.05  # rrt only: probability of growing towards a sampled goal state (target in the goal disc)
    # The plan must bring the target within goal_fraction * env.goal.radius of the goal: well inside the disc, so a
    # policy or tracker that ends a little off the plan still succeeds (1.0: plans ended at the disc's edge, e.g.
    # Env 1's 4.7 cm from the centre of a 5 cm disc).
    goal_fraction: float = 0.5
    # Metres every cube keeps from every wall (0 = sliding along walls allowed, the earlier plans): a plan that
    # slides the target along a wall relies on friction the 2-D model knows only nominally.
    clearance: float = 0.02
    # Cubes also keep `clearance` from MuJoCo's rim, half a cube outside each table edge (false: centres only stay on
    # the table, the earlier plans, which may slide the target along the rim).
    rim: bool = False
    # Replace the plan's transit detours (only the hand moves) by direct moves, checked by replay
    # (leaper/planning/shortcut.py); false keeps the search's path as found.
    shortcut: bool = True
    min_control_steps: int = 1  # a sampled control is held for min..max control steps of env.control_dt
    max_control_steps: int = 10
    substeps: int = 10  # pymunk steps per control step (10 ms each at 10 Hz control)
    # Weight of the target's SE(2) subspace in the state distance: RRT then extends nodes whose target is near a
    # sample (4: Env 3 QS solved 2/10 in 60 s; 10: 4/4).
    target_weight: float = 10.0
    cell_target: float = 0.04  # kpiece/syclop: grid cell size (m) of the projection on the target's x, y
    cell_hand: float = 0.08  # kpiece: grid cell size (m) of the projection on the hand's x, y
    syclop_grid: int = 10  # syclop_*: cells per side of the target-xy decomposition of the table
    progress_period: float = 1.0  # seconds between progress lines (elapsed, tree size, best goal distance)
    attempts: int = 1  # independent searches (seeds derived from seed); `select` says which solved plan is kept
    # Which of the attempts' solved plans is kept: steps (the fewest steps) | progress (the fewest steps until the target
    # is progress_fraction of its geodesic distance nearer the goal, around the walls: leaper/planning/progress.py) |
    # executable (the largest fraction of its states from which the open-loop plan's rest reaches the goal in the
    # scene's nominal MuJoCo model: leaper/planning/executable.py).
    select: str = "steps"
    progress_fraction: float = 0.25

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
            raise ConfigError(f"planner.attempts={self.attempts}: must be >= 1 searches (planner.select says which solved plan is kept)")
        if self.select not in SELECTIONS:
            raise ConfigError(f"planner.select={self.select!r}: must be one of {', '.join(SELECTIONS)}")
        if not 0 < self.progress_fraction < 1:
            raise ConfigError(f"planner.progress_fraction={self.progress_fraction}: must be in (0, 1) (a fraction of the target's "
                              "geodesic distance to the goal)")
        return self
