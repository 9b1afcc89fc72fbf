"""The rearrangement environment in MuJoCo, batched over `num_envs` independent worlds.

Observation (16-d): (x, y, sin yaw, cos yaw) of hand, target, cube 2, cube 3 in the world frame (with
`env.obs_velocities`, beyond the paper, 28-d: then each body's (vx, vy, wz), in the same order);
achieved goal = the target's (x, y); desired goal = the goal's (x, y). Action = the hand's SE(2)
velocity (vx, vy, wz) in the world frame, clipped to the action limits, held for one 0.1 s control
step. Reward 0 inside the goal disc, -1 outside; success = in the disc at the episode's last step.

Each env owns a copy of the MjModel, so every episode can draw its own physics (domain
randomisation, the paper's appendix). Worlds are stepped by a small thread pool: `mj_step`
releases the GIL, so two threads use both cores (measured in benchmarks/env_throughput.py).
"""

from __future__ import annotations

import copy
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np

from leaper.envs.base import Step, sparse_reward
from leaper.envs.mjcf import RIM, ModelLayout, build_model, pair_friction
from leaper.scene import BODIES, HAND, TARGET, Scene

# Warnings after which MuJoCo has reset or corrupted the simulation state on its own.
FAULT_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADCTRL,
)


def observation(states: np.ndarray) -> np.ndarray:
    """The 16-d observation (x, y, sin, cos per body) of C-states [..., 4, 3]."""
    s = np.asarray(states)
    obs = np.stack([s[..., 0], s[..., 1], np.sin(s[..., 2]), np.cos(s[..., 2])], axis=-1)
    return obs.reshape(s.shape[:-2] + (4 * len(BODIES),)).astype(np.float32)


class PhysicsRandomiser:
    """Per-episode physics draws: cube masses and every entity's friction ~ Normal(nominal, k * nominal).

    A draw below `min_fraction * nominal` is invalid (a non-physical or degenerate value) and is
    redrawn, as the paper resamples invalid parameters. With k = 2 and min_fraction = 0.05 (the
    paper's law and our redraw floor) a draw is nominal x (mean 2.04, median 1.82; 27 % of draws are
    below nominal). Each contact pair then gets the geometric mean of its two entities' frictions
    (`mjcf.pair_friction`): for two such draws a median of 1.65 x nominal (MuJoCo's default, the
    larger of the two, would give 2.7 x: Env 3's wall-target pair above 1.0 in 70 % of episodes).
    """

    def __init__(self, scene: Scene, nominal: mujoco.MjModel):
        self.cfg = scene.config.randomisation
        self.cube_bodies = [nominal.body(n).id for n in BODIES[1:]]
        self.mass0 = nominal.body_mass.copy()
        self.inertia0 = nominal.body_inertia.copy()
        self.friction0 = nominal.geom_friction[:, 0].copy()
        # One friction draw per physical entity: all of the hand's boxes share one, and so do the
        # rim's four sides; the table and each wall are entities of their own.
        rim = {nominal.geom(n).id for n in RIM}
        groups: dict[int | str, list[int]] = {}
        for g in range(nominal.ngeom):
            body = int(nominal.geom_bodyid[g])
            key = body if body != 0 else ("rim" if g in rim else -(g + 1))
            groups.setdefault(key, []).append(g)
        self.friction_groups = list(groups.values())
        # The entity of each friction draw, in the order `apply` returns them (hand, target, cube2, cube3 by body name;
        # table and each wall by geom name; "rim"): what eval.json's per-episode physics["friction"] lists mean.
        self.friction_names = [k if k == "rim" else nominal.body(k).name if isinstance(k, int) and k > 0
                               else nominal.geom(-k - 1).name for k in groups]
        self.pair_geoms = (nominal.pair_geom1.copy(), nominal.pair_geom2.copy())

    def _draw(self, rng: np.random.Generator, nominal: float, std_factor: float) -> float:
        if std_factor == 0:
            return nominal
        while True:
            v = rng.normal(nominal, std_factor * nominal)
            if v >= self.cfg.min_fraction * nominal:
                return float(v)

    def apply(self, model: mujoco.MjModel, rng: np.random.Generator | None) -> dict[str, list[float]]:
        """Write a draw into `model` (nominal physics when rng is None); returns the values drawn."""
        masses, frictions = [], []
        for b in self.cube_bodies:
            m = self.mass0[b] if rng is None else self._draw(rng, self.mass0[b], self.cfg.mass_std)
            model.body_mass[b] = m
            model.body_inertia[b] = self.inertia0[b] * (m / self.mass0[b])
            masses.append(float(m))
        for geoms in self.friction_groups:
            f0 = self.friction0[geoms[0]]
            f = f0 if rng is None else self._draw(rng, f0, self.cfg.friction_std)
            model.geom_friction[geoms, 0] = f
            frictions.append(float(f))
        g1, g2 = self.pair_geoms
        model.pair_friction[:, :2] = pair_friction(model.geom_friction[g1, 0], model.geom_friction[g2, 0])[:, None]
        return {"mass": masses, "friction": frictions}


class RearrangementEnv:
    """Batched goal-conditioned MuJoCo env of one Scene (implements `leaper.envs.base.GoalEnv`)."""

    obs_dim = 4 * len(BODIES)
    goal_dim = 2
    action_dim = 3
    state_shape = (len(BODIES), 3)

    def __init__(
        self,
        scene: Scene,
        num_envs: int = 1,
        seed: int = 0,
        randomise: bool | None = None,
        obs_noise: bool | None = None,
        threads: int | None = None,
        obs_velocities: bool | None = None,
    ):
        self.scene = scene
        cfg = scene.config
        self.num_envs = int(num_envs)
        self.horizon = scene.horizon
        self.action_high = scene.action_limits.astype(np.float32)
        self.randomise = cfg.randomisation.enabled if randomise is None else bool(randomise)
        self.obs_noise = cfg.obs_noise.enabled if obs_noise is None else bool(obs_noise)
        self.obs_velocities = cfg.obs_velocities if obs_velocities is None else bool(obs_velocities)
        self.obs_dim = (4 + 3 * self.obs_velocities) * len(BODIES)
        self.nominal = build_model(scene)
        self.layout = ModelLayout(self.nominal)
        self.substeps = int(round(scene.control_dt / cfg.physics.timestep))
        self.models = [copy.copy(self.nominal) for _ in range(self.num_envs)]
        self.datas = [mujoco.MjData(m) for m in self.models]
        self.randomiser = PhysicsRandomiser(scene, self.nominal)
        self.physics = [self.randomiser.apply(m, None) for m in self.models]
        # Separate streams: start-state draws (S), physics draws, observation noise.
        self.rng = np.random.default_rng(seed)
        self.goal = np.broadcast_to(scene.goal.astype(np.float32), (self.num_envs, 2)).copy()
        self.t = np.zeros(self.num_envs, dtype=np.int64)
        self.faulted = np.zeros(self.num_envs, dtype=bool)
        self.fault_count = 0
        self._warn0 = np.zeros((self.num_envs, len(FAULT_WARNINGS)), dtype=np.int64)
        n_threads = cfg.physics.threads if threads is None else threads
        n_threads = max(1, min(int(n_threads), self.num_envs))
        self._chunks = [c for c in np.array_split(np.arange(self.num_envs), n_threads) if len(c)]
        self._pool = ThreadPoolExecutor(n_threads) if n_threads > 1 else None
        self._qpos = np.zeros((self.num_envs, self.nominal.nq))
        self._qvel = np.zeros((self.num_envs, self.nominal.nv))

    # --- GoalEnv --------------------------------------------------------------------------
    def sample_start(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return self.scene.sample_start(rng, n)

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        return sparse_reward(achieved_goal, desired_goal, self.scene.goal_radius)

    def reset(self, states: np.ndarray | None = None, mask: np.ndarray | None = None) -> dict[str, np.ndarray]:
        idx = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        if states is None:
            states = self.sample_start(self.rng, len(idx))
        states = np.asarray(states, dtype=np.float64).reshape(len(idx), *self.state_shape)
        for s in states:
            self.scene.check_state(s, what="reset state")
        for i, s in zip(idx, states):
            m, d = self.models[i], self.datas[i]
            self.physics[i] = self.randomiser.apply(m, self.rng if self.randomise else None)
            mujoco.mj_resetData(m, d)
            self.layout.write_state(d.qpos, s, self.scene.cube_size)
            mujoco.mj_setConst(m, d)  # masses changed: refresh derived constants
            mujoco.mj_resetData(m, d)  # mj_setConst leaves kinematics behind; start clean again
            self.layout.write_state(d.qpos, s, self.scene.cube_size)
            mujoco.mj_forward(m, d)
            self._qpos[i] = d.qpos
            self._qvel[i] = d.qvel
            self._warn0[i] = 0
        self.t[idx] = 0
        self.faulted[idx] = False
        return self.observe()

    def step(self, action: np.ndarray) -> Step:
        action = np.clip(np.asarray(action, dtype=np.float64).reshape(self.num_envs, 3), -self.action_high, self.action_high)
        if self._pool is None:
            self._step_chunk(np.arange(self.num_envs), action)
        else:
            list(self._pool.map(lambda c: self._step_chunk(c, action), self._chunks))
        self.t += 1
        warn = np.array([[d.warning[w].number for w in FAULT_WARNINGS] for d in self.datas])
        fault = np.any(warn > self._warn0, axis=1) | ~np.all(np.isfinite(self._qpos), axis=1)
        self._warn0 = warn
        new_faults = fault & ~self.faulted
        self.fault_count += int(new_faults.sum())
        self.faulted |= fault
        obs = self.observe()
        reward = self.compute_reward(obs["achieved_goal"], obs["desired_goal"])
        return Step(
            obs=obs["observation"],
            achieved_goal=obs["achieved_goal"],
            desired_goal=obs["desired_goal"],
            reward=reward,
            done=(self.t >= self.horizon) | self.faulted,
            success=(reward == 0) & ~self.faulted,
            fault=self.faulted.copy(),
        )

    def _step_chunk(self, chunk: np.ndarray, action: np.ndarray) -> None:
        for i in chunk:
            m, d = self.models[i], self.datas[i]
            d.ctrl[:] = action[i]
            mujoco.mj_step(m, d, nstep=self.substeps)
            self._qpos[i] = d.qpos
            self._qvel[i] = d.qvel

    def get_states(self) -> np.ndarray:
        return self.layout.read_states(self._qpos)

    def observe(self) -> dict[str, np.ndarray]:
        states = self.get_states()
        noisy = states
        if self.obs_noise:
            n = self.scene.config.obs_noise
            scale = np.array([n.position, n.position, n.yaw])
            noisy = states + self.rng.uniform(-1.0, 1.0, size=states.shape) * scale
        obs = observation(noisy)
        if self.obs_velocities:
            velocities = self.layout.read_velocities(self._qvel).reshape(self.num_envs, -1)
            obs = np.concatenate([obs, velocities.astype(np.float32)], axis=1)
        return {
            "observation": obs,
            "achieved_goal": states[:, TARGET, :2].astype(np.float32),
            "desired_goal": self.goal.copy(),
        }

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False)
            self._pool = None

    # --- helpers for controllers and evaluation -------------------------------------------
    def hand_state(self) -> np.ndarray:
        return self.get_states()[:, HAND]

    def rng_state(self) -> dict:
        return self.rng.bit_generator.state

    def set_rng_state(self, state: dict) -> None:
        self.rng.bit_generator.state = state
