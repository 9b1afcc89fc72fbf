"""The one controller interface that evaluation calls, and its three implementations.

    controller.reset(env, mask)        # new episodes start in the envs selected by mask (all when None)
    actions = controller.act(obs, t)   # obs = env.observe()-style dict, t = control step of the episode

- `PolicyController`: a learned LeaPER/HER policy (`leaper.learning.policy.load_policy`).
- `OpenLoopController`: the paper's "Open-Loop": the plan executed in MuJoCo by a velocity
  controller that tracks the plan's hand states (closed-loop on the hand, open-loop on the objects).
- `ILQRController`: iLQR around the planned trajectory, initialised with the plan's controls, then
  applied with its time-varying feedback gains u_t = U_t + K_t (x_t - X_t).

The iLQR controller is computed once, on the scene's nominal MuJoCo model, from the plan's start
state, and then evaluated under randomised physics and start states: that is what the paper's
baseline did (iLQR around xi_P), and the learned policy also never sees the episode's physics.
Computing it per episode on the randomised model would be an oracle with privileged physics (and
100x the compute). It feeds back MuJoCo's full state (velocities, heights, tilts: more than the
policy observes, which can only help the baseline); with observation noise on, the poses in that
state are the noisy observed ones.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import mujoco
import numpy as np

from leaper.control.config import ControllerConfig
from leaper.control.ilqr import ILQRResult, ilqr
from leaper.control.mujoco_dynamics import MuJoCoDynamics, full_state, tracking_cost
from leaper.envs.mjcf import build_model, ModelLayout
from leaper.errors import ArtifactError, LeaperError
from leaper.planning.plan import Plan
from leaper.scene import BODIES, HAND, Scene, wrap_angle


class Controller(Protocol):
    name: str

    def reset(self, env, mask: np.ndarray | None = None) -> None: ...

    def act(self, obs: dict[str, np.ndarray], t: int) -> np.ndarray: ...


def observed_states(observation: np.ndarray) -> np.ndarray:
    """C-states [B, 4, 3] from 16-d observations (x, y, sin, cos per body)."""
    o = np.asarray(observation, dtype=np.float64).reshape(len(observation), len(BODIES), 4)
    return np.stack([o[..., 0], o[..., 1], np.arctan2(o[..., 2], o[..., 3])], axis=-1)


def plan_reference(plan: Plan, dt: float, horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """The plan per control step: states [horizon+1, 4, 3] and controls [horizon, 3].

    A control held k*dt becomes k steps; states between knots are interpolated linearly (exact for
    the hand, which moves at the constant planned velocity). After the plan ends the reference
    holds its last state with zero velocity; a plan longer than the horizon is cut at the horizon.
    """
    steps = np.maximum(1, np.rint(plan.durations / dt).astype(int))
    states, controls = [plan.states[0]], []
    for k, n in enumerate(steps):
        delta = plan.states[k + 1] - plan.states[k]
        delta[:, 2] = wrap_angle(delta[:, 2])
        for j in range(1, n + 1):
            states.append(plan.states[k] + delta * (j / n))
            controls.append(plan.controls[k])
    states, controls = np.asarray(states), np.asarray(controls).reshape(-1, 3)
    if len(controls) < horizon:
        pad = horizon - len(controls)
        states = np.concatenate([states, np.repeat(states[-1:], pad, axis=0)])
        controls = np.concatenate([controls, np.zeros((pad, 3))])
    return states[: horizon + 1], controls[:horizon]


class PolicyController:
    name = "policy"

    def __init__(self, checkpoint: str | Path):
        try:
            from leaper.learning.policy import load_policy
        except ImportError as exc:
            raise LeaperError(f"controller=policy needs the learner (leaper.learning.policy): {exc}") from None
        self.policy = load_policy(checkpoint)

    def reset(self, env, mask=None) -> None:
        pass  # the policy is a function of (observation, goal): nothing to restart

    def act(self, obs, t):
        return np.asarray(self.policy.act(obs["observation"], obs["desired_goal"]), dtype=np.float64)


class OpenLoopController:
    """Velocity control of the hand along the plan: u = u_plan + gain * (hand_plan - hand) / dt.

    gain = 1 is dead-beat (reach the planned pose in one step); the default 0.5 was chosen for
    hand tracking in nominal physics, not for task success.
    """

    name = "open_loop"

    def __init__(self, scene: Scene, plan: Plan, gain: float = 0.5, horizon: int | None = None):
        self.scene = scene
        self.gain = float(gain)
        self.ref_states, self.ref_controls = plan_reference(plan, scene.control_dt, horizon or scene.horizon)
        self.limits = scene.action_limits

    def reset(self, env, mask=None) -> None:
        pass  # time-indexed: the episode's step t selects the reference

    def act(self, obs, t):
        t = min(int(t), len(self.ref_controls) - 1)
        hand = observed_states(obs["observation"])[:, HAND]
        err = self.ref_states[t, HAND] - hand
        err[:, 2] = wrap_angle(err[:, 2])
        u = self.ref_controls[t] + self.gain * err / self.scene.control_dt
        return np.clip(u, -self.limits, self.limits)


class ILQRController:
    """Time-varying LQR feedback around the iLQR-optimised plan (see the module docstring)."""

    name = "ilqr"

    def __init__(self, scene: Scene, plan: Plan, cfg: ControllerConfig, progress=None, horizon: int | None = None):
        self.scene = scene
        model = build_model(scene)
        self.layout = ModelLayout(model)
        substeps = int(round(scene.control_dt / scene.config.physics.timestep))
        self.dynamics = MuJoCoDynamics(model, substeps, cfg.fd_eps, method=cfg.linearization, threads=scene.config.physics.threads)
        ref_states, ref_controls = plan_reference(plan, scene.control_dt, horizon or scene.horizon)
        x_ref = np.stack([full_state(self.layout, model, s, scene.cube_size) for s in ref_states])
        self.cost = tracking_cost(self.dynamics, scene, cfg, x_ref, ref_controls)
        lim = scene.action_limits
        self.result: ILQRResult = ilqr(
            self.dynamics, self.cost, x_ref[0], ref_controls, max_iterations=cfg.iterations, tol=cfg.tol,
            u_min=-lim, u_max=lim, callback=progress,
        )
        self.env = None

    def reset(self, env, mask=None) -> None:
        self.env = env

    def info(self) -> dict:
        r = self.result
        return {"iterations": r.iterations, "converged": r.converged, "reason": r.reason, "cost_initial": r.costs[0],
                "cost": r.cost, "seconds": r.seconds, "seconds_per_iteration": r.seconds_per_iteration,
                "linearize_seconds": r.linearize_seconds}

    def feedback_state(self, i: int, observed: np.ndarray) -> np.ndarray:
        """Env i's MuJoCo state; with observation noise on, its planar poses are the observed (noisy) ones.

        Without noise the true state is used as is: the float32 observation's rounding (~1e-8 m)
        would otherwise be fed through the gains.
        """
        d = self.env.datas[i]
        qpos = d.qpos.copy()
        if not getattr(self.env, "obs_noise", False):
            return np.concatenate([qpos, d.qvel])
        true = self.layout.read_states(qpos)
        obs = observed.copy()
        obs[:, 2] = true[:, 2] + wrap_angle(obs[:, 2] - true[:, 2])  # keep the hinge's unwrapped yaw
        qpos[self.layout.hand_qpos] = obs[HAND]
        for k, a in enumerate(self.layout.cube_qpos, start=1):
            qpos[a : a + 2] = obs[k, :2]
            dq = np.array([np.cos((obs[k, 2] - true[k, 2]) / 2), 0.0, 0.0, np.sin((obs[k, 2] - true[k, 2]) / 2)])
            quat = np.empty(4)
            mujoco.mju_mulQuat(quat, dq, qpos[a + 3 : a + 7])  # a world-z yaw correction, tilt kept
            qpos[a + 3 : a + 7] = quat
        return np.concatenate([qpos, d.qvel])

    def act(self, obs, t):
        if self.env is None:
            raise LeaperError("ILQRController.act before reset(env)")
        observed = observed_states(obs["observation"])
        return np.stack([self.result.control(t, self.feedback_state(i, observed[i])) for i in range(len(observed))])


def plan_horizon(scene: Scene, plan: Plan) -> int:
    """Episode length for executing a plan: the env's horizon, or the plan's length if it is longer.

    PC-RRT plans can be longer than the learner's 50-step episodes; cutting them short would fail
    the plan-following baselines by construction, so they get the time their plan needs.
    """
    steps = int(np.maximum(1, np.rint(plan.durations / scene.control_dt)).sum())
    return max(scene.horizon, steps)


def make_controller(cfg: ControllerConfig, scene: Scene, plan: Plan | None = None, checkpoint: str | None = None,
                    progress=None, horizon: int | None = None) -> Controller:
    """The controller `cfg.name` for `scene`: policy needs a checkpoint, open_loop and ilqr a plan.

    `horizon`: the episode length the plan-following controllers are built for (default scene.horizon).
    """
    if cfg.name == "policy":
        if checkpoint is None:
            raise ArtifactError("controller=policy needs checkpoint=<run folder of leaper train or a checkpoint file>")
        return PolicyController(checkpoint)
    if plan is None:
        raise ArtifactError(f"controller={cfg.name} needs a plan: plan=<plan.npz>")
    plan.check_env(scene.name)
    if cfg.name == "open_loop":
        return OpenLoopController(scene, plan, cfg.tracking_gain, horizon=horizon)
    if cfg.name == "ilqr":
        return ILQRController(scene, plan, cfg, progress=progress, horizon=horizon)
    raise LeaperError(f"controller={cfg.name!r}: unknown; choose policy, open_loop or ilqr")
