"""The Scene: one spec of the rearrangement task that drives both physics engines.

A C-state (the paper's q) is an array `[4, 3]` of SE(2) poses (x, y, yaw) in the table's world
frame, in the fixed body order `BODIES` = hand, target, cube 2, cube 3. The planner's pymunk
world and the learner's MuJoCo model are both generated from a Scene, so a plan state maps 1-to-1
onto a MuJoCo reset state (zero velocities).

The Scene itself imports no physics engine: its overlap test is a small separating-axis check on
the 2-D footprints, so start states can be sampled and plan states checked before (and without)
building either engine.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, is_dataclass
from typing import Any

import numpy as np

from leaper.envs.config import EnvConfig
from leaper.errors import ConfigError, InvalidStateError

BODIES = ("hand", "target", "cube2", "cube3")
HAND, TARGET, CUBE2, CUBE3 = range(4)
# Contact is allowed (pushing needs it); deeper interpenetration than this is an invalid state.
PENETRATION_TOL = 2e-3


def box_corners(cx: float, cy: float, sx: float, sy: float) -> np.ndarray:
    """Corners of an axis-aligned box in its own frame, counter-clockwise, shape [4, 2]."""
    hx, hy = sx / 2, sy / 2
    return np.array([[cx - hx, cy - hy], [cx + hx, cy - hy], [cx + hx, cy + hy], [cx - hx, cy + hy]])


def transform(points: np.ndarray, pose) -> np.ndarray:
    """Points [k, 2] from a body frame into the world, for the body at pose (x, y, yaw)."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    rot = np.array([[c, -s], [s, c]])
    return points @ rot.T + np.asarray(pose[:2])


def penetration(a: np.ndarray, b: np.ndarray) -> float:
    """Penetration depth of two convex polygons (separating-axis theorem); <= 0 when apart."""
    depth = np.inf
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        pa, pb = a @ normals.T, b @ normals.T
        overlap = np.minimum(pa.max(0), pb.max(0)) - np.maximum(pa.min(0), pb.min(0))
        depth = min(depth, float(overlap.min()))
    return depth


@dataclass(frozen=True)
class Scene:
    """Geometry and task of one rearrangement environment, built from an `EnvConfig`."""

    config: EnvConfig

    @classmethod
    def from_config(cls, config: EnvConfig) -> "Scene":
        """The scene of a config, refused (ConfigError / InvalidStateError) unless x_I and the goal make sense."""
        scene = cls(config.validate())
        scene.check_state(scene.x_I, what="the start configuration x_I")
        scene.check_goal()
        return scene

    @property
    def hash(self) -> str:
        """Identity of the geometry and task (see `scene_hash`), stored in plans and checkpoints."""
        return scene_hash(self.config)

    # --- geometry -------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.config.name

    @property
    def x_I(self) -> np.ndarray:
        """The start configuration: poses of hand, target, cube 2, cube 3, shape [4, 3]."""
        c = self.config
        return np.array([c.hand.start, c.cubes.target, *c.cubes.others], dtype=np.float64)

    @property
    def hand_boxes(self) -> np.ndarray:
        """Hand footprint boxes [k, 4] = (cx, cy, size_x, size_y) in the hand frame."""
        return np.asarray(self.config.hand.boxes, dtype=np.float64)

    @property
    def cube_size(self) -> float:
        return float(self.config.cubes.size)

    @property
    def walls(self) -> np.ndarray:
        """Immovable walls [w, 5] = (cx, cy, size_x, size_y, yaw)."""
        return np.asarray(self.config.walls, dtype=np.float64).reshape(-1, 5)

    @property
    def goal(self) -> np.ndarray:
        return np.asarray(self.config.goal.position, dtype=np.float64)

    @property
    def goal_radius(self) -> float:
        return float(self.config.goal.radius)

    @property
    def table(self) -> tuple[float, float, float, float]:
        t = self.config.table
        return (t.x_min, t.x_max, t.y_min, t.y_max)

    @property
    def horizon(self) -> int:
        return int(self.config.horizon)

    @property
    def control_dt(self) -> float:
        return float(self.config.control_dt)

    @property
    def action_limits(self) -> np.ndarray:
        return np.asarray(self.config.action_limits, dtype=np.float64)

    def body_polygons(self, body: int) -> list[np.ndarray]:
        """Convex pieces of a body's footprint in its own frame."""
        if body == HAND:
            return [box_corners(*b) for b in self.hand_boxes]
        return [box_corners(0.0, 0.0, self.cube_size, self.cube_size)]

    def wall_polygons(self) -> list[np.ndarray]:
        return [transform(box_corners(0.0, 0.0, w[2], w[3]), (w[0], w[1], w[4])) for w in self.walls]

    def footprints(self, state: np.ndarray) -> list[list[np.ndarray]]:
        """World-frame polygons of every body at a C-state: `[body][piece] -> [4, 2]`."""
        return [[transform(p, state[i]) for p in self.body_polygons(i)] for i in range(len(BODIES))]

    # --- task -----------------------------------------------------------------------------
    def goal_distance(self, states: np.ndarray) -> np.ndarray:
        """Distance of the target's centre to the goal, for C-states [..., 4, 3]."""
        return np.linalg.norm(np.asarray(states)[..., TARGET, :2] - self.goal, axis=-1)

    def in_goal(self, states: np.ndarray) -> np.ndarray:
        return self.goal_distance(states) <= self.goal_radius

    # --- validity -------------------------------------------------------------------------
    def state_problem(self, state: np.ndarray) -> str | None:
        """Why a C-state is invalid (off the table, into a wall, bodies interpenetrating), or None."""
        state = np.asarray(state, dtype=np.float64)
        if state.shape != (len(BODIES), 3) or not np.all(np.isfinite(state)):
            return f"expected a finite C-state of shape (4, 3), got shape {state.shape}"
        x0, x1, y0, y1 = self.table
        for i, name in enumerate(BODIES):
            x, y = state[i, :2]
            if not (x0 <= x <= x1 and y0 <= y <= y1):
                return f"{name} at ({x:.3f}, {y:.3f}) is off the table [{x0}, {x1}] x [{y0}, {y1}]"
        feet = self.footprints(state)
        walls = self.wall_polygons()
        for i, name in enumerate(BODIES):
            for piece in feet[i]:
                for w in walls:
                    if penetration(piece, w) > PENETRATION_TOL:
                        return f"{name} overlaps a wall"
            for j in range(i + 1, len(BODIES)):
                if any(penetration(p, q) > PENETRATION_TOL for p in feet[i] for q in feet[j]):
                    return f"{name} overlaps {BODIES[j]}"
        return None

    def check_state(self, state: np.ndarray, what: str = "C-state") -> None:
        problem = self.state_problem(state)
        if problem is not None:
            raise InvalidStateError(f"{what} of scene {self.name} is invalid: {problem}")

    def check_goal(self) -> None:
        """A goal the target's centre cannot reach would cost a whole planning time limit to discover."""
        (gx, gy), (x0, x1, y0, y1) = self.goal, self.table
        if not (x0 <= gx <= x1 and y0 <= gy <= y1):
            raise ConfigError(f"env.goal.position=[{gx:g}, {gy:g}] of scene {self.name} is off the table [{x0:g}, {x1:g}] x "
                              f"[{y0:g}, {y1:g}]; move the goal onto the table (env.goal.position in the scene file)")
        point = np.array([gx, gy])
        for i, wall in enumerate(self.wall_polygons()):
            e, d = np.roll(wall, -1, axis=0) - wall, point - wall
            if np.all(e[:, 0] * d[:, 1] - e[:, 1] * d[:, 0] > 0):  # counter-clockwise polygon: left of every edge
                raise ConfigError(f"env.goal.position=[{gx:g}, {gy:g}] of scene {self.name} is inside env.walls[{i}]; "
                                  "move the goal or the wall")

    def sample_start(self, rng: np.random.Generator, n: int = 1, max_tries: int = 1000) -> np.ndarray:
        """n states from the test-time start distribution S: x_I plus uniform noise on every body.

        Noisy states that interpenetrate are redrawn, so S contains only valid states.
        """
        noise = self.config.start_noise
        scale = np.array([noise.position, noise.position, noise.yaw])
        out = np.empty((n, len(BODIES), 3))
        for k in range(n):
            for _ in range(max_tries):
                s = self.x_I + rng.uniform(-1.0, 1.0, size=(len(BODIES), 3)) * scale
                if self.state_problem(s) is None:
                    out[k] = s
                    break
            else:
                raise InvalidStateError(
                    f"scene {self.name}: no valid start state in {max_tries} draws; reduce env.start_noise"
                )
        return out


# What a plan state, a goal and hence a learned policy mean: the bodies' shapes, x_I, the walls, the
# table and the goal. Masses, frictions, start noise, horizon and MuJoCo settings are left out, so
# evaluating under other physics or noise (a robustness test) is not refused as another scene.
SCENE_KEYS = {
    "table": ("x_min", "x_max", "y_min", "y_max"),
    "hand": ("start", "boxes"),
    "cubes": ("size", "target", "others"),
    "walls": None,
    "goal": ("position", "radius"),
}


def scene_hash(config: EnvConfig | dict[str, Any]) -> str:
    """12 hex digits of a SHA-256 over the geometry and task of an env config (an `EnvConfig` or its asdict)."""
    data = asdict(config) if is_dataclass(config) else dict(config)
    part = {k: data.get(k) if keys is None else {f: (data.get(k) or {}).get(f) for f in keys} for k, keys in SCENE_KEYS.items()}
    text = json.dumps(as_floats(part), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def as_floats(x):
    """Numbers as rounded floats, so 1 and 1.0 (YAML ints, typed floats) hash alike."""
    if isinstance(x, dict):
        return {k: as_floats(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [as_floats(v) for v in x]
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return round(float(x), 9)
    return x


def wrap_angle(a):
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi
