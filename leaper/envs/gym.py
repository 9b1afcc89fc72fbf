"""Gymnasium registration: the rearrangement scenes as goal-conditioned `gymnasium.Env`s.

`import leaper` registers `leaper/Env1-v0`, `leaper/Env2-v0`, `leaper/Env3-v0` and
`leaper/Scene-v0` (a user's scene file: `gymnasium.make("leaper/Scene-v0", scene="my/env/mine.yaml")`),
so another library's agent (Stable-Baselines3's HER, say) runs on the paper's tasks unchanged:

    env = gymnasium.make("leaper/Env1-v0")
    obs, info = env.reset(seed=0)                            # a start state from S
    obs, info = env.reset(options={"plan": "plan.npz"})      # a LeaPER reset: a random valid plan state
    obs, info = env.reset(options={"plan": "plan.npz", "plan_index": 10})  # or a chosen one
    obs, info = env.reset(options={"state": c_state})        # any C-state [4, 3] (hand, target, cube 2, cube 3)

The observation is a Dict (`observation` 16-d, 28-d with `env.obs_velocities`, which Env 3's scene sets: pass
`overrides=["env.obs_velocities=false"]` for the paper's 16-d; `achieved_goal` and `desired_goal` 2-d, float32),
the action the hand's SE(2) velocity in physical units, the reward the paper's sparse one, also
available as the vectorised `compute_reward(achieved_goal, desired_goal, info)` that HER needs;
`info["is_success"]` says whether the target is in the goal disc now. An episode is truncated at
the scene's horizon and terminated only by a simulator fault. The physics is the batched
`RearrangementEnv` with one world (domain randomisation as configured in the scene, seeded from
`reset(seed=...)`): this module adds no physics of its own.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import gymnasium
import numpy as np
from gymnasium import spaces

SHIPPED = {"leaper/Env1-v0": "env1", "leaper/Env2-v0": "env2", "leaper/Env3-v0": "env3"}
USER_SCENE = "leaper/Scene-v0"


class LeaperGoalEnv(gymnasium.Env):
    """One world of a rearrangement scene behind the gymnasium API (see the module docstring)."""

    metadata = {"render_modes": []}

    def __init__(self, scene: Any = "env1", overrides: Sequence[str] = (), randomise: bool | None = None,
                 obs_noise: bool | None = None, render_mode: str | None = None):
        from leaper.envs.rearrangement import RearrangementEnv
        from leaper.scene import Scene

        if render_mode is not None:
            raise ValueError(f"render_mode={render_mode!r}: leaper envs do not render; view runs with `leaper eval` (eval.rrd)")
        if not isinstance(scene, Scene):
            from leaper.config import scene_config

            scene = Scene.from_config(scene_config(scene, overrides))
        self.scene = scene
        self.render_mode = None
        self.sim = RearrangementEnv(scene, num_envs=1, seed=0, randomise=randomise, obs_noise=obs_noise, threads=1)
        high = scene.action_limits.astype(np.float32)
        self.action_space = spaces.Box(-high, high, dtype=np.float32)

        def vector(n: int) -> spaces.Box:  # poses (m) and sin/cos of yaw: left unbounded, so no library clips them
            return spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)

        self.observation_space = spaces.Dict({"observation": vector(self.sim.obs_dim), "achieved_goal": vector(self.sim.goal_dim),
                                              "desired_goal": vector(self.sim.goal_dim)})
        self._t = 0

    # --- gymnasium API ----------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        state = self._start_state(options or {})
        # The episode's physics draw (and observation noise) come from a stream derived from
        # np_random, so reset(seed=s) repeats the episode exactly.
        self.sim.set_rng_state(np.random.default_rng(int(self.np_random.integers(2**63))).bit_generator.state)
        obs = self.sim.reset(states=state[None])
        self._t = 0
        return self._single(obs), {"is_success": bool(self.scene.in_goal(state)), "state": state.copy()}

    def step(self, action):
        s = self.sim.step(np.asarray(action, dtype=np.float64).reshape(1, -1))
        self._t += 1
        obs = {"observation": s.obs[0], "achieved_goal": s.achieved_goal[0], "desired_goal": s.desired_goal[0]}
        info = {"is_success": bool(s.success[0]), "fault": bool(s.fault[0])}
        terminated = bool(s.fault[0])  # MuJoCo reported a divergence: the episode cannot go on
        truncated = self._t >= self.scene.horizon and not terminated
        return obs, float(s.reward[0]), terminated, truncated, info

    def compute_reward(self, achieved_goal, desired_goal, info=None):
        """The sparse reward (0 inside the goal disc, -1 outside), vectorised over leading axes."""
        return self.sim.compute_reward(achieved_goal, desired_goal)

    def compute_terminated(self, achieved_goal, desired_goal, info=None):
        return np.zeros(np.shape(achieved_goal)[:-1], dtype=bool)  # reaching the goal does not end an episode

    def compute_truncated(self, achieved_goal, desired_goal, info=None):
        return np.zeros(np.shape(achieved_goal)[:-1], dtype=bool)  # the horizon is counted in step()

    def close(self):
        self.sim.close()

    # --- helpers ----------------------------------------------------------------------------
    def _start_state(self, options: dict[str, Any]) -> np.ndarray:
        if options.get("state") is not None:
            state = np.asarray(options["state"], dtype=np.float64).reshape(self.sim.state_shape)
            self.scene.check_state(state, what="reset(options={'state': ...})")
            return state
        if options.get("plan") is not None:
            from leaper.planning.plan import Plan

            plan = options["plan"] if isinstance(options["plan"], Plan) else Plan.load(options["plan"])
            plan.check_scene(self.scene)
            ids = plan.reset_state_ids(self.scene)  # the states LeaPER resets to (no deep overlap)
            index = options.get("plan_index")
            if index is None:
                index = ids[int(self.np_random.integers(len(ids)))]
            elif int(index) not in ids:
                raise ValueError(f"plan_index={index}: not a valid reset state of the plan (valid: {ids[0]}..{ids[-1]}, "
                                 f"{len(ids)} of {len(plan.states)})")
            return plan.states[int(index)].copy()
        return self.scene.sample_start(self.np_random, 1)[0]

    def _single(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {k: v[0] for k, v in obs.items()}


def register_envs() -> None:
    """Register the shipped scenes and `leaper/Scene-v0` (idempotent)."""
    entry = f"{__name__}:LeaperGoalEnv"
    for env_id, scene in SHIPPED.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry, kwargs={"scene": scene})
    if USER_SCENE not in gymnasium.registry:
        gymnasium.register(id=USER_SCENE, entry_point=entry)


def make_env(scene: str | Path, **kwargs) -> gymnasium.Env:
    """`gymnasium.make` for a shipped scene name (`env2`) or a scene file (`my/env/mine.yaml`)."""
    return gymnasium.make(USER_SCENE, scene=str(scene), **kwargs)
