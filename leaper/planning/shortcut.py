"""Shortcutting a PC-RRT plan's transit moves: plans no longer than they need to be.

A kinodynamic RRT or KPIECE path is the first one the tree found, full of random detours; most of
them are *transit*: the hand moves while no cube does (or, in the weld model, the welded target
rides along rigidly). A transit span from plan state a to state b can be replaced by the fastest
constant-velocity move of the hand from its pose at a to its pose at b (k control steps within the
action limits), if that move meets nothing on the way. Pushing spans are kept as planned: their
outcome depends on contact, which only the planner's search has explored.

Each candidate is checked the only way that is exact for a physics model: the new controls are
replayed from state a to the plan's end in the planner's own model (every later push starts from
the same state up to float rounding), and the shortcut is kept only if every replayed state is
valid and the last one is still in the goal. Spans are tried from the start of the plan, the whole
span first and then shorter ones, so the result is a plan of the same pushes with direct transits.
"""

from __future__ import annotations

import math

import numpy as np

from leaper.planning.geometry import relative, wrap
from leaper.planning.physics import PushingModel
from leaper.planning.rollout import rollout
from leaper.scene import Scene

_SAME = 1e-9  # metres / radians: a body that moved less than this did not move
_TRIES = (1.0, 0.75, 0.5, 0.25)  # fractions of a transit span tried as one shortcut


def _transit(a: np.ndarray, b: np.ndarray, weld: bool) -> bool:
    """Whether the step from flat state a to b moved only the hand (and a welded target)."""
    if np.max(np.abs(a[6:] - b[6:])) > _SAME:
        return False
    if np.max(np.abs(a[3:6] - b[3:6])) <= _SAME:
        return True
    return weld and np.max(np.abs(np.subtract(relative(a[0:3], a[3:6]), relative(b[0:3], b[3:6])))) <= _SAME


def _direct(a: np.ndarray, b: np.ndarray, limits: np.ndarray, dt: float) -> tuple[int, np.ndarray]:
    """The fewest steps k and the constant world-frame velocity that move the hand from a to b."""
    delta = np.array([b[0] - a[0], b[1] - a[1], wrap(b[2] - a[2])])
    k = max(1, math.ceil(float(np.max(np.abs(delta) / (limits * dt))) - 1e-9))
    return k, delta / (k * dt)


def shortcut(model: PushingModel, scene: Scene, states: np.ndarray, controls: np.ndarray, goal_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Shortcut the transit spans of a plan: flat states [T+1, 12] and one control per step [T, 3].

    `goal_radius` is the planner's goal (goal_fraction * radius): a shortcut plan must still end
    inside it. Returns the new (states, controls); the first state is unchanged.
    """
    dt, limits = scene.control_dt, np.asarray(scene.action_limits, dtype=np.float64)
    weld = model.contact == "weld"

    a = 0
    while a < len(controls):
        b = a
        while b < len(controls) and _transit(states[b], states[b + 1], weld):
            b += 1
        if b - a < 2:
            a = b + 1 if b == a else b
            continue
        step = b - a  # past the span if no shortcut of it works
        for frac in _TRIES:
            end = a + max(2, int(round(frac * (b - a))))
            k, u = _direct(states[a], states[end], limits, dt)
            if k >= end - a:
                continue
            new_controls = np.concatenate([np.repeat(u[None], k, axis=0), controls[end:]])
            tail, invalid = rollout(model, states[a], new_controls, np.ones(len(new_controls), dtype=int), dt)
            if not invalid and float(scene.goal_distance(tail[-1].reshape(4, 3))) <= goal_radius:
                states = np.concatenate([states[:a], tail])
                controls = np.concatenate([controls[:a], new_controls])
                step = k
                break
        a += step
    return states, controls
