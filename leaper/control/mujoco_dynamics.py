"""The rearrangement scene's MuJoCo dynamics as iLQR sees them: one 0.1 s control step and its Jacobians.

`step` works on MuJoCo's full state x = (qpos [nq], qvel [nv]); the cubes' free joints hold
quaternions, so differences are tangent vectors (`mj_differentiatePos`). iLQR's cost, Jacobians
and gains use the planar tangent coordinates only: (x, y, yaw) of the 4 bodies and their rates,
24 of MuJoCo's 2 nv = 42. Heights and tilts are held by the table's contact; the plan (SE(2)
poses) says nothing about them, and their stiff resting contact sits exactly on the contact
boundary at a reset, where `mjd_transitionFD` gave entries of 1e21 (measured).

Linearisation, measured on a PC-RRT-like Env 1 push (prediction of the pose change for random
1-10 mm perturbations; /tmp scripts, summarised in the README):
- "chain": substep Jacobians of `mujoco.mjd_transitionFD` (eps 1e-6) multiplied across the 50
  substeps (A = A_50 ... A_1, B = sum_k A_50 ... A_{k+1} B_k), out-of-plane rows dropped per
  substep. Exact for the local map, but the pushing contacts make that map non-smooth at the
  micrometre scale: entries up to 7e7, median relative prediction error ~1 at 1-10 mm.
- "step" (default): central differences of the whole 0.1 s step, eps = 1e-3 (mm scale), all
  T x 55 perturbed rollouts batched through `mujoco.rollout` on the env's threads: a secant over
  the scale of deviations that matter, entries <= 1e3, median error 0.43 at 1 mm, 0.88 at 1 cm.
  Same cost order (~1.5-3.5 s per 50-step linearisation on this 2-core machine, load-dependent).
"""

from __future__ import annotations

import mujoco
import numpy as np

from leaper.control.config import ControllerConfig
from leaper.control.ilqr import QuadraticCost
from leaper.envs.mjcf import ModelLayout
from leaper.scene import BODIES, TARGET, Scene


class MuJoCoDynamics:
    """`leaper.control.ilqr.Dynamics` of one MjModel, `substeps` MuJoCo steps per control.

    `step` works on the full state; `diff`, `linearize` and the cost work on the planar tangent
    coordinates `planar` (x, y, yaw of every body and their rates: 24 of MuJoCo's 42), see the
    module docstring for why. `method` = "chain" (substep Jacobians of mjd_transitionFD, chained)
    or "step" (finite differences of the whole control step, batched through `mujoco.rollout`).
    """

    def __init__(self, model: mujoco.MjModel, substeps: int, fd_eps: float = 1e-6, method: str = "step", threads: int = 2):
        if model.na:
            raise ValueError("actuator activations are not part of this state; the scene's actuators have none")
        if method not in ("chain", "step"):
            raise ValueError(f"method must be 'chain' or 'step', got {method!r}")
        self.model = model
        self.data = mujoco.MjData(model)
        self.substeps = int(substeps)
        self.eps = float(fd_eps)
        self.method = method
        self.nq, self.nv, self.nu = model.nq, model.nv, model.nu
        dofs = np.concatenate(pose_dofs(model))
        self.planar = np.concatenate([dofs, self.nv + dofs])  # indices into the 2 nv tangent vector
        self.target_qpos = int(model.jnt_qposadr[model.joint(f"{BODIES[TARGET]}_free").id])  # x, y, z, quaternion
        self.n = len(self.planar)
        self._A = np.zeros((2 * self.nv, 2 * self.nv))
        self._B = np.zeros((2 * self.nv, self.nu))
        self._datas = [mujoco.MjData(model) for _ in range(max(1, threads))]
        self._spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.u_max = model.actuator_ctrlrange[:, 1].copy()

    def set_state(self, x: np.ndarray) -> None:
        d = self.data
        mujoco.mj_resetData(self.model, d)  # also clears the solver's warm start: step() is a function of (x, u)
        d.qpos[:] = x[: self.nq]
        d.qvel[:] = x[self.nq :]

    def get_state(self) -> np.ndarray:
        return np.concatenate([self.data.qpos, self.data.qvel])

    def step(self, x: np.ndarray, u: np.ndarray, t: int = 0) -> np.ndarray:
        self.set_state(x)
        self.data.ctrl[:] = u
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        return self.get_state()

    def full_diff(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """x - y in MuJoCo's full tangent space [2 nv]: qpos difference over unit time, then qvel difference."""
        dq = np.empty(self.nv)
        mujoco.mj_differentiatePos(self.model, dq, 1.0, y[: self.nq], x[: self.nq])
        return np.concatenate([dq, x[self.nq :] - y[self.nq :]])

    def diff(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return self.full_diff(x, y)[self.planar]

    def perturb(self, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        """x + dx for a planar tangent vector dx [n]."""
        full = np.zeros(2 * self.nv)
        full[self.planar] = dx
        qpos = x[: self.nq].copy()
        mujoco.mj_integratePos(self.model, qpos, full[: self.nv], 1.0)
        return np.concatenate([qpos, x[self.nq :] + full[self.nv :]])

    def linearize(self, x: np.ndarray, u: np.ndarray, t: int = 0) -> tuple[np.ndarray, np.ndarray]:
        A, B = self.linearize_trajectory(np.asarray(x)[None], np.asarray(u)[None])
        return A[0], B[0]

    def linearize_trajectory(self, X: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(A [T, n, n], B [T, n, nu]) at every (X[t], U[t]), t < T = len(U)."""
        if self.method == "chain":
            AB = [self._chain(X[t], U[t]) for t in range(len(U))]
            return np.stack([a for a, _ in AB]), np.stack([b for _, b in AB])
        return self._whole_step(X[: len(U)], U)

    def _chain(self, x, u):
        # Perturbations out of the plane (height, tilt) are dropped after every substep: the
        # table's contact holds them, and their stiff, switching contact makes them blow up otherwise.
        self.set_state(x)
        m, d = self.model, self.data
        d.ctrl[:] = u
        r = self.planar
        A = np.eye(self.n)
        B = np.zeros((self.n, self.nu))
        for _ in range(self.substeps):
            mujoco.mjd_transitionFD(m, d, self.eps, False, self._A, self._B, None, None)
            Ak = self._A[np.ix_(r, r)]
            A = Ak @ A
            B = Ak @ B + self._B[r]
            mujoco.mj_step(m, d)
        return A, B

    def _whole_step(self, X, U):
        """Central differences of the whole control step, all T steps x (1 + 2 (n + nu)) rollouts in one batch."""
        T, n, nu, eps = len(U), self.n, self.nu, self.eps
        k = 1 + 2 * (n + nu)
        starts = np.empty((T, k, len(X[0])))
        controls = np.repeat(U[:, None, :], k, axis=1)
        # Control perturbations stay inside the ctrlrange (MuJoCo clamps beyond it): one-sided at a limit.
        u_hi = np.minimum(U + eps, self.u_max)
        u_lo = np.maximum(U - eps, -self.u_max)
        for t in range(T):
            starts[t, :] = X[t]
            for j in range(n):
                e = np.zeros(n)
                e[j] = eps
                starts[t, 1 + 2 * j] = self.perturb(X[t], e)
                starts[t, 2 + 2 * j] = self.perturb(X[t], -e)
            for j in range(nu):
                controls[t, 1 + 2 * (n + j), j] = u_hi[t, j]
                controls[t, 2 + 2 * (n + j), j] = u_lo[t, j]
        init = np.stack([self._physics_state(x) for x in starts.reshape(T * k, -1)])
        ctrl = np.repeat(controls.reshape(T * k, 1, nu), self.substeps, axis=1)
        from mujoco import rollout

        states, _ = rollout.rollout(self.model, self._datas, init, ctrl)
        final = states[:, -1, 1 : 1 + self.nq + self.nv].reshape(T, k, -1)  # FULLPHYSICS: time, qpos, qvel, ...
        A = np.empty((T, n, n))
        B = np.empty((T, n, nu))
        for t in range(T):
            base = final[t, 0]
            d = np.stack([self.diff(final[t, i], base) for i in range(1, k)], axis=1)
            A[t] = (d[:, 0 : 2 * n : 2] - d[:, 1 : 2 * n : 2]) / (2 * eps)
            span = np.maximum(u_hi[t] - u_lo[t], 1e-12)
            B[t] = (d[:, 2 * n :: 2] - d[:, 2 * n + 1 :: 2]) / span
        return A, B

    def _physics_state(self, x):
        d = self._datas[0]
        mujoco.mj_resetData(self.model, d)
        d.qpos[:] = x[: self.nq]
        d.qvel[:] = x[self.nq :]
        out = np.empty(mujoco.mj_stateSize(self.model, self._spec))
        mujoco.mj_getState(self.model, d, out, self._spec)
        return out


def full_state(layout: ModelLayout, model: mujoco.MjModel, state: np.ndarray, cube_size: float) -> np.ndarray:
    """MuJoCo state (qpos, qvel) of a C-state [4, 3]: cubes flat on the table, at rest."""
    qpos = model.qpos0.copy()
    layout.write_state(qpos, state, cube_size)
    return np.concatenate([qpos, np.zeros(model.nv)])


def pose_dofs(model: mujoco.MjModel) -> list[np.ndarray]:
    """Per body (hand, target, cube 2, cube 3): the tangent indices of its planar (x, y, yaw) pose."""
    out = [np.array([model.jnt_dofadr[model.joint(f"hand_{j}").id] for j in ("x", "y", "yaw")])]
    for name in BODIES[1:]:
        a = int(model.jnt_dofadr[model.joint(f"{name}_free").id])
        out.append(np.array([a, a + 1, a + 5]))  # free joint dofs: linear x y z, then angular x y z (local frame)
    return out


def tracking_cost(dynamics: MuJoCoDynamics, scene: Scene, cfg: ControllerConfig, x_ref: np.ndarray, u_ref: np.ndarray) -> QuadraticCost:
    """The quadratic tracking cost around the plan (weights from `conf/controller/ilqr.yaml`).

    Weights are per 1 cm of position error (a body's yaw: `w_yaw` times that per 0.1 rad), 0.1 m/s or
    rad/s of velocity and a full-limit control; the target's final position carries `w_terminal`
    against the goal centre (`terminal: goal`) or the plan's last state (`terminal: plan`).
    The cost lives in the planar coordinates `dynamics.planar`: pose errors of the 4 bodies
    [x, y, yaw each], then their rates.

    Why these defaults (measured on Env 1's PC-RRT plan, tuning seed 12345; see the README): the
    plan is quasistatic and does not reach the goal when replayed in MuJoCo, so the task is carried
    by the target's path and the terminal goal term, not by the hand's or the cubes' planned poses;
    with the former weights (hand 1, cubes 0.1, yaw 1, control 0.1, terminal 100 at the plan's end)
    iLQR stalled 8 cm from the goal in nominal physics, with these it ends 1-2.5 cm from it. Yaw
    matters for success only through the contacts, and a full weight on the spinning plan's hand
    yaw dominated the cost. A 10x larger control cost than before keeps the gains moderate.
    """
    weights = [cfg.w_hand, cfg.w_target, cfg.w_cubes, cfg.w_cubes]
    pose = np.concatenate([[w / 0.01**2, w / 0.01**2, cfg.w_yaw * w / 0.1**2] for w in weights])
    q = np.concatenate([pose, np.full(len(pose), cfg.w_velocity / 0.1**2)])
    q_f = q.copy()
    q_f[3 * TARGET : 3 * TARGET + 2] += cfg.w_terminal / 0.01**2
    x_ref = np.array(x_ref, dtype=np.float64)
    if cfg.terminal == "goal":
        # Move the final reference's target onto the goal centre (a world-frame shift of the free joint):
        # the plan may end anywhere inside the goal disc, and the centre leaves the most margin.
        shift = np.zeros(dynamics.n)
        target_xy = x_ref[-1][dynamics.target_qpos : dynamics.target_qpos + 2]
        shift[3 * TARGET : 3 * TARGET + 2] = scene.goal - target_xy
        x_ref[-1] = dynamics.perturb(x_ref[-1], shift)
    R = np.diag(cfg.w_control / scene.action_limits**2)
    return QuadraticCost(Q=np.diag(q), R=R, Q_f=np.diag(q_f), x_ref=x_ref, u_ref=u_ref)
