"""A hand-scripted straight push recorded as a `Plan`: a stand-in for PC-RRT in tests and benchmarks.

The hand drives straight at the target along the start-to-goal direction, pushes it until the
target is within `stop_at` of the goal, then holds still (a plan that keeps pushing knocks the
target past the goal, as a calibration with a scripted push showed). The states are recorded from the MuJoCo env with
nominal physics, so they are valid reset states. It is not the paper's planner: results that use
it say so.
"""

from __future__ import annotations

import numpy as np

from leaper.envs.rearrangement import RearrangementEnv
from leaper.planning.plan import Plan
from leaper.scene import HAND, TARGET, Scene


def scripted_push_plan(scene: Scene, hold_steps: int = 3, stop_at: float = 0.02, max_steps: int | None = None) -> Plan:
    env = RearrangementEnv(scene, num_envs=1, seed=0, randomise=False, obs_noise=False, threads=1)
    try:
        env.reset(scene.x_I[None])
        direction = scene.goal - scene.x_I[TARGET, :2]
        direction /= np.linalg.norm(direction)
        speed = float(np.min(scene.action_limits[:2]))
        states, controls = [env.get_states()[0]], []
        max_steps = max_steps or scene.horizon
        held = 0
        while len(controls) < max_steps and held < hold_steps:
            s = states[-1]
            if np.linalg.norm(s[TARGET, :2] - scene.goal) <= stop_at:
                u = np.zeros(3)
                held += 1
            else:
                # Steer the hand onto the line through the target (a P-term across the push direction).
                lateral = s[TARGET, :2] - s[HAND, :2]
                lateral -= direction * (lateral @ direction)
                v = speed * direction + 2.0 * lateral
                u = np.array([*np.clip(v, -scene.action_limits[:2], scene.action_limits[:2]), -2.0 * s[HAND, 2]])
            env.step(u[None])
            controls.append(u)
            states.append(env.get_states()[0])
        return Plan(
            states=np.asarray(states),
            controls=np.asarray(controls),
            durations=np.full(len(controls), scene.control_dt),
            meta={"env": scene.name, "contact": "scripted", "solved": bool(scene.in_goal(states[-1])),
                  "goal_distance_m": float(scene.goal_distance(states[-1]))},
        )
    finally:
        env.close()
