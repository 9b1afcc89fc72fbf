"""Replaying a plan's controls in the planner's pymunk model: how plans are checked, not assumed."""

from __future__ import annotations

import numpy as np

from leaper.planning.physics import PushingModel
from leaper.planning.plan import Plan
from leaper.scene import Scene

DEFAULT_SUBSTEPS = 10


def control_steps(durations: np.ndarray, control_dt: float) -> np.ndarray:
    """Whole control steps of `control_dt` in each duration (plans hold controls k * dt)."""
    return np.maximum(1, np.rint(np.asarray(durations) / control_dt).astype(int))


def rollout(model: PushingModel, start: np.ndarray, controls: np.ndarray, steps: np.ndarray, dt: float) -> tuple[np.ndarray, list[int]]:
    """States after every control step [sum(steps)+1, 12] and the indices where each control ends.

    Also returns which states the model found invalid (indices), so callers can refuse them.
    """
    s = [float(v) for v in np.asarray(start, dtype=np.float64).reshape(-1)]
    out = [s]
    invalid = []
    for u, k in zip(np.asarray(controls, dtype=np.float64), steps):
        for _ in range(int(k)):
            s, valid = model.step(s, float(u[0]), float(u[1]), float(u[2]), dt)
            out.append(s)
            if not valid:
                invalid.append(len(out) - 1)
    return np.asarray(out), invalid


def replay(scene: Scene, plan: Plan, contact: str | None = None, substeps: int | None = None) -> np.ndarray:
    """The C-states [T'+1, 4, 3] reached by applying `plan`'s controls from x_I in the pymunk model.

    `contact` and `substeps` default to those the plan was made with (plan.json). A control held
    k * control_dt gives k states, so for plans from `plan_scene` (one control per step) the result
    lines up with `plan.states`.
    """
    contact = contact or plan.meta.get("contact", "quasistatic")
    substeps = int(substeps or plan.meta.get("substeps", DEFAULT_SUBSTEPS))
    # Plans made before planner.clearance (or planner.rim) existed have none in their planner config: 0 (false).
    made_with = plan.meta.get("planner", {})
    model = PushingModel(scene, contact, substeps, float(made_with.get("clearance", 0.0)), bool(made_with.get("rim", False)))
    steps = control_steps(plan.durations, scene.control_dt)
    states, _ = rollout(model, scene.x_I, plan.controls, steps, scene.control_dt)
    return states.reshape(-1, 4, 3)
