"""The one controller interface that evaluation calls, and its three implementations.

    controller.reset(env, mask, start_index)
                                       # new episodes start in the envs selected by mask (all when None); the
                                       # others hold none that counts (evaluation's last, partial batch pads
                                       # with them), so a controller may skip its work there. start_index [B]:
                                       # the plan state each env's episode starts in (eval.start=plan), else None
    actions = controller.act(obs, t)   # obs = env.observe()-style dict, t = control step of the episode

- `PolicyController`: a learned LeaPER/HER policy (`leaper.learning.policy.load_policy`).
- `OpenLoopController`: the paper's "Open-Loop": the plan executed in MuJoCo by a velocity
  controller that tracks the plan's hand states (closed-loop on the hand, open-loop on the objects).
  An episode started in plan state k (eval.start=plan) executes the plan's rest from knot k: which
  segments of a plan MuJoCo can execute, beside the policy's success from the same states.
- `ILQRController`: iLQR around the planned trajectory, initialised with the plan's controls, then
  applied with its time-varying feedback gains u_t = U_t + K_t (x_t - X_t); optionally re-solved on
  a receding horizon from each episode's current MuJoCo state (`controller.replan_every`).

The iLQR controller is computed on the scene's nominal MuJoCo model (the plan solve from the plan's
start state; the receding-horizon solves from the episode's state) and evaluated under randomised
physics and start states: that is what the paper's baseline did (iLQR around xi_P), and the learned
policy also never sees the episode's physics. Solving on the randomised model would be an oracle
with privileged physics. It feeds back MuJoCo's state (more than the policy observes, which can
only help the baseline); with observation noise on, the poses in that state are the noisy observed ones.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Protocol

import mujoco
import numpy as np

from leaper.control.config import ControllerConfig
from leaper.control.ilqr import ILQRResult, QuadraticCost, fddp, ilqr
from leaper.control.mujoco_dynamics import MuJoCoDynamics, full_state, tracking_cost
from leaper.envs.mjcf import build_model, ModelLayout
from leaper.errors import ArtifactError, LeaperError
from leaper.planning.plan import Plan
from leaper.scene import BODIES, HAND, Scene, wrap_angle


class Controller(Protocol):
    name: str

    def reset(self, env, mask: np.ndarray | None = None, start_index: np.ndarray | None = None) -> None: ...

    def act(self, obs: dict[str, np.ndarray], t: int) -> np.ndarray: ...


def observed_states(observation: np.ndarray) -> np.ndarray:
    """C-states [B, 4, 3] from 16-d observations (x, y, sin, cos per body)."""
    o = np.asarray(observation, dtype=np.float64).reshape(len(observation), len(BODIES), 4)
    return np.stack([o[..., 0], o[..., 1], np.arctan2(o[..., 2], o[..., 3])], axis=-1)


def unwrap_yaw(states: np.ndarray) -> np.ndarray:
    """C-states [T, 4, 3] with every body's yaw made continuous in time (steps below pi)."""
    out = np.array(states, dtype=np.float64)
    out[..., 2] = np.unwrap(out[..., 2], axis=0)
    return out


def knot_steps(plan: Plan, dt: float) -> np.ndarray:
    """The control step [len(plan) + 1] at which the plan reaches each of its states: a control held k*dt is k steps."""
    return np.concatenate([[0], np.cumsum(np.maximum(1, np.rint(plan.durations / dt).astype(int)))])


def plan_reference(plan: Plan, dt: float, horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """The plan per control step: states [horizon+1, 4, 3] and controls [horizon, 3].

    A control held k*dt becomes k steps; states between knots are interpolated linearly (exact for
    the hand, which moves at the constant planned velocity). After the plan ends the reference
    holds its last state with zero velocity; a plan longer than the horizon is cut at the horizon.
    Yaws are unwrapped along the plan (continuous, possibly beyond +-pi): the hand's yaw is an
    unwrapped hinge in MuJoCo, so a wrapped reference would ask it for a 2 pi turn in one step.
    """
    steps = np.diff(knot_steps(plan, dt))
    knots = unwrap_yaw(plan.states)
    states, controls = [knots[0]], []
    for k, n in enumerate(steps):
        delta = knots[k + 1] - knots[k]
        for j in range(1, n + 1):
            states.append(knots[k] + delta * (j / n))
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

    def reset(self, env, mask=None, start_index=None) -> None:
        pass  # the policy is a function of (observation, goal): nothing to restart

    def act(self, obs, t):
        return np.asarray(self.policy.act(obs["observation"], obs["desired_goal"]), dtype=np.float64)


class OpenLoopController:
    """Velocity control of the hand along the plan: u = u_plan + gain * (hand_plan - hand) / dt.

    gain = 1 is dead-beat (reach the planned pose in one step); the default 0.5 was chosen for
    hand tracking in nominal physics, not for task success. An episode reset with start_index k
    follows the reference from the control step at which the plan reaches knot k (the plan's rest).
    """

    name = "open_loop"

    def __init__(self, scene: Scene, plan: Plan, gain: float = 0.5, horizon: int | None = None):
        self.scene = scene
        self.gain = float(gain)
        self.knot_steps = knot_steps(plan, scene.control_dt)
        # The reference runs a whole episode past the plan's end (its last state, zero control), so that an episode
        # started at any knot and run `horizon` steps ends with the hand held at the plan's last state. Cut at the
        # horizon instead, a plan at least as long as the horizon has no such padding, and a tail would repeat the
        # plan's last control to the episode's end.
        self.ref_states, self.ref_controls = plan_reference(plan, scene.control_dt, int(self.knot_steps[-1]) + (horizon or scene.horizon))
        self.limits = scene.action_limits
        self.offset = np.zeros(1, dtype=int)

    def reset(self, env, mask=None, start_index=None) -> None:
        # time-indexed: step t of an episode started at knot k reads the reference at knot k's step + t
        self.offset = np.zeros(env.num_envs, dtype=int) if start_index is None else self.knot_steps[np.asarray(start_index)]

    def act(self, obs, t):
        t = np.minimum(int(t) + self.offset, len(self.ref_controls) - 1)
        hand = observed_states(obs["observation"])[:, HAND]
        err = self.ref_states[t, HAND] - hand
        err[:, 2] = wrap_angle(err[:, 2])
        u = self.ref_controls[t] + self.gain * err / self.scene.control_dt
        return np.clip(u, -self.limits, self.limits)


def nominal_model(scene: Scene) -> mujoco.MjModel:
    """The MjModel an env with nominal physics steps: `build_model` plus the randomiser's nominal draw.

    Not `build_model` alone: its contact pairs' second tangential friction is 0.005 (the XML's
    friction list is one value short), which the env's randomiser overwrites with the pair's
    friction; iLQR on the bare model planned against cubes that slide 45 cm after a tap.
    """
    from leaper.envs.rearrangement import PhysicsRandomiser

    model = build_model(scene)
    PhysicsRandomiser(scene, model).apply(model, None)
    return model


def tracking_problem(scene: Scene, plan: Plan, cfg: ControllerConfig, dynamics: MuJoCoDynamics, horizon: int) -> QuadraticCost:
    """The plan solve's problem: the tracking cost around the plan over `horizon` steps; its `x_ref` are the plan's
    states as `dynamics`' MuJoCo states (x_ref[0] the solve's start) and its `u_ref` the plan's controls (the solve's
    initial controls). One definition for the controller and the benchmarks that re-solve it."""
    ref_states, ref_controls = plan_reference(plan, scene.control_dt, horizon)
    layout = ModelLayout(dynamics.model)
    x_ref = np.stack([full_state(layout, dynamics.model, s, scene.cube_size) for s in ref_states])
    return tracking_cost(dynamics, scene, cfg, x_ref, ref_controls)


class ILQRController:
    """iLQR around the plan, applied with its time-varying gains; optionally re-solved on a receding horizon.

    The plan solve: iLQR over the whole episode from the plan's start on the nominal model,
    initialised with the plan's controls (the paper's baseline). With `replan_every` = k > 0, every
    k steps each episode re-solves the next `window` steps from its current MuJoCo state (still on
    the nominal model: no privileged physics), warm-started from its previous window (then the plan
    solve), tracking the plan solve's optimum (X*, U*), or with `window_reference=plan` the plan
    itself, with the same weights and, as terminal weight, the plan solve's cost-to-go Hessian at
    the window's end (the real goal term when the window reaches the episode's end). Every solve is
    recorded (`info()`).
    """

    name = "ilqr"

    def __init__(self, scene: Scene, plan: Plan, cfg: ControllerConfig, progress=None, horizon: int | None = None):
        self.scene = scene
        self.cfg = cfg
        model = nominal_model(scene)
        self.layout = ModelLayout(model)
        substeps = int(round(scene.control_dt / scene.config.physics.timestep))
        self.dynamics = MuJoCoDynamics(model, substeps, cfg.fd_eps, method=cfg.linearization, threads=scene.config.physics.threads,
                                       coords=cfg.coords, fd_timestep=cfg.fd_timestep)
        self.cost = tracking_problem(scene, plan, cfg, self.dynamics, horizon or scene.horizon)
        self.limits = scene.action_limits
        solve_kw = dict(max_iterations=cfg.iterations, tol=cfg.tol, u_min=-self.limits, u_max=self.limits, callback=progress,
                        max_seconds=cfg.max_seconds, regularization=cfg.regularization)
        if cfg.shooting == "multiple":  # FDDP: the plan's states are the initial nodes
            self.result: ILQRResult = fddp(self.dynamics, self.cost, self.cost.x_ref[0], self.cost.u_ref, self.cost.x_ref, **solve_kw)
        else:
            self.result = ilqr(self.dynamics, self.cost, self.cost.x_ref[0], self.cost.u_ref, **solve_kw)
        self.env = None
        self.windows: list[tuple[int, ILQRResult] | None] = []
        self.window_solves: list[dict] = []
        self.act_seconds = 0.0
        self.episodes = 0

    def reset(self, env, mask=None, start_index=None) -> None:
        if start_index is not None:  # check_inputs refuses eval.start=plan for ilqr: its solves start at the plan's start
            raise LeaperError("the iLQR controller follows its plan from the plan's first state; use eval.start=S")
        self.env = env
        self.windows = [None] * env.num_envs
        self.active = np.ones(env.num_envs, dtype=bool) if mask is None else np.asarray(mask, dtype=bool).copy()
        self.episodes += int(self.active.sum())

    def info(self) -> dict:
        out = {**self.result.summary(), "seconds_per_iteration": self.result.seconds_per_iteration,
               "coords": self.dynamics.coords, "state_dim": int(self.dynamics.n)}
        if self.cfg.replan_every:
            out["windows"] = {**window_solves_summary(self.window_solves), "per_solve": self.window_solves}
        out["act_seconds_per_episode"] = self.act_seconds / max(1, self.episodes)  # per evaluated episode (padding is skipped)
        return out

    def window_cost(self, t: int) -> QuadraticCost:
        """The cost of the window solved at step t: the next `window` steps (fewer at the end) around the reference
        `cfg.window_reference` (the plan solve's optimum, or the plan), with the plan solve's cost-to-go Hessian as
        terminal weight, or the task's own terminal term (goal centre) when the window reaches the episode's end."""
        T = len(self.result.U)
        H = min(self.cfg.window, T - t)
        X_ref, U_ref = (self.cost.x_ref, self.cost.u_ref) if self.cfg.window_reference == "plan" else (self.result.X, self.result.U)
        x_ref = X_ref[t : t + H + 1].copy()
        if t + H == T:
            x_ref[-1], Q_f = self.cost.x_ref[T], self.cost.Q_f
        else:
            Q_f = self.result.Vxx[t + H] if self.result.Vxx is not None else self.cost.Q[t + H]
        return QuadraticCost(Q=self.cost.Q[t : t + H], R=self.cost.R[t : t + H], Q_f=Q_f, x_ref=x_ref, u_ref=U_ref[t : t + H])

    def _solve_window(self, t: int, x: np.ndarray, previous: tuple[int, ILQRResult] | None) -> ILQRResult:
        cost = self.window_cost(t)
        H = cost.horizon
        u_init = cost.u_ref.copy()
        if previous is not None:  # warm start: the rest of the previous window, then the reference's controls
            t0, r = previous
            rest = r.U[t - t0 :][:H]
            u_init[: len(rest)] = rest
        r = ilqr(self.dynamics, cost, x, u_init, max_iterations=self.cfg.window_iterations, tol=self.cfg.tol,
                 u_min=-self.limits, u_max=self.limits, regularization=self.cfg.regularization)
        self.window_solves.append({"t": t, "steps": H, **r.summary()})
        return r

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
        t0 = time.perf_counter()
        observed = observed_states(obs["observation"])
        k, T = self.cfg.replan_every, len(self.result.U)
        out = []
        for i in range(len(observed)):
            if not self.active[i]:  # padding of a partial batch: no solve, no feedback (its actions are dropped)
                out.append(np.zeros(len(self.limits)))
                continue
            x = self.feedback_state(i, observed[i])
            if k and t % k == 0 and t < T:
                self.windows[i] = (t, self._solve_window(t, x, self.windows[i]))
            w = self.windows[i]
            if w is not None and t - w[0] < len(w[1].U):
                out.append(w[1].control(t - w[0], x))
            else:
                out.append(self.result.control(t, x))
        self.act_seconds += time.perf_counter() - t0
        return np.stack(out)


def window_solves_summary(solves: list[dict]) -> dict:
    """How receding-horizon window solves (their `ILQRResult.summary()`s) went: count, stop reasons, medians."""
    reasons: dict[str, int] = {}
    for w in solves:
        reasons[w["reason"]] = reasons.get(w["reason"], 0) + 1
    median = lambda key: float(np.median([w[key] for w in solves])) if solves else None  # noqa: E731
    return {"solves": len(solves), "reasons": reasons, "iterations_median": median("iterations"),
            "cost_decrease_median": median("cost_decrease"), "seconds_median": median("seconds")}


def plan_horizon(scene: Scene, plan: Plan) -> int:
    """Episode length for executing a plan: the env's horizon, or the plan's length if it is longer.

    PC-RRT plans can be longer than the learner's 50-step episodes; cutting them short would fail
    the plan-following baselines by construction, so they get the time their plan needs.
    """
    return max(scene.horizon, int(knot_steps(plan, scene.control_dt)[-1]))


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
