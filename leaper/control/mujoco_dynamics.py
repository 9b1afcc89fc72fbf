"""The rearrangement scene's MuJoCo dynamics as iLQR sees them: one 0.1 s control step and its Jacobians.

`step` works on MuJoCo's full state x = (qpos [nq], qvel [nv]); the cubes' free joints hold
quaternions, so differences are tangent vectors (`mj_differentiatePos`). iLQR's cost, Jacobians
and gains use planar tangent coordinates only: `coords="pose"` (default) the (x, y, yaw) of the
4 bodies (12 of MuJoCo's 2 nv = 42), `coords="full"` also their rates (24). Heights and tilts are
held by the table's contact; the plan (SE(2) poses) says nothing about them, and their stiff
resting contact sits exactly on the contact boundary at a reset, where `mjd_transitionFD` gave
entries of 1e21 (measured). Rates at the 0.1 s control boundaries are set by the hand's servo
and the table's friction, and their columns carried the blow-up through contact: on the 88-step
Env 1 plan (measured before the model fix below, on the bare `build_model`) the full 5 mm
Jacobians had spectral radius up to 7.1 (1 mm: 55), the pose-only 2 mm ones at most 2.7.
Pose-only differences also skip the columns of bodies clear of all contact (`engaged`), which
are the identity (tested equal to the dense differences).

Linearisation ("step", default): central differences of the whole 0.1 s step, all perturbed
rollouts of a trajectory batched through `mujoco.rollout` on the env's threads, optionally on a
coarser MuJoCo timestep (`fd_timestep`, default 10 ms: a smoothed derivative model; the true
step keeps 2 ms). On the 61-step Env 1 plan in the env's nominal physics, random 3 mm pose and
10 % control perturbations of contact steps were predicted with median relative error 3.6 (2 ms)
and 1.2 (10 ms, a third of the cost): through pushing contact no secant is a good local model.
"chain" (substep `mjd_transitionFD` Jacobians chained over the 50 substeps, out-of-plane rows
dropped per substep) is exact for the local map but had entries up to 7e7 through contact.
"""

from __future__ import annotations

import copy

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

    def __init__(self, model: mujoco.MjModel, substeps: int, fd_eps: float = 1e-6, method: str = "step", threads: int = 2,
                 coords: str = "full", fd_timestep: float | None = None):
        if coords not in ("full", "pose"):
            raise ValueError(f"coords must be 'full' or 'pose', got {coords!r}")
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
        self._pose_dofs = np.stack(pose_dofs(model))  # [4 bodies, 3]
        dofs = self._pose_dofs.ravel()
        # Indices into the 2 nv tangent vector. "pose" drops the rates: at the 0.1 s control boundaries
        # they are not free state (the servo sets the hand's within ~5 ms, table friction stops a
        # released cube within ~0.1 s), and their contact-impulse columns were what made the full
        # Jacobians explode (see the module docstring).
        self.coords = coords
        self.planar = dofs if coords == "pose" else np.concatenate([dofs, self.nv + dofs])
        self.target_qpos = int(model.jnt_qposadr[model.joint(f"{BODIES[TARGET]}_free").id])  # x, y, z, quaternion
        self.n = len(self.planar)
        self._A = np.zeros((2 * self.nv, 2 * self.nv))
        self._B = np.zeros((2 * self.nv, self.nu))
        # The "step" differences may use a coarser MuJoCo timestep than `step` itself (a smoothed,
        # cheaper derivative model: softer contact, fewer substeps); the line search always uses `step`.
        self.fd_model, self.fd_substeps = model, self.substeps
        if fd_timestep is not None and fd_timestep != model.opt.timestep:
            self.fd_model = copy.deepcopy(model)
            self.fd_model.opt.timestep = fd_timestep
            self.fd_substeps = max(1, int(round(self.substeps * model.opt.timestep / fd_timestep)))
        self._datas = [mujoco.MjData(self.fd_model) for _ in range(max(1, threads))]
        self._spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.u_max = model.actuator_ctrlrange[:, 1].copy()
        # Which body each tangent column moves (hand, target, cube 2, cube 3), for `engaged`.
        bodies = [model.body("hand").id] + [model.body(name).id for name in BODIES[1:]]
        self._col_body_ids = bodies
        self._body_slot = {b: i for i, b in enumerate(bodies)}
        self._col_body = np.tile(np.repeat(np.arange(len(bodies)), 3), len(self.planar) // 12)
        self.dense = False  # True: perturb every column (the reference `engaged` is tested against)
        # A copy whose contact pairs fire within `contact_margin`: a geometric proximity probe, never stepped.
        # The margin covers the eps perturbation and 10 ms of travel (a probe interval) at the hand's top speed.
        self.contact_margin = 2 * self.eps + 0.01
        self._probe_model = copy.deepcopy(model)
        self._probe_model.pair_margin[:] = self.contact_margin
        self._probe_model.pair_gap[:] = 0.0
        self._probe = mujoco.MjData(self._probe_model)
        self.table_geom = model.geom("table").id
        slot = np.array([self._body_slot.get(int(b), -1) for b in model.geom_bodyid])
        self._geom_slot = slot  # geom -> 0..3 (hand, target, cube 2, cube 3) or -1 (world)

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
        """Central differences of the whole control step, all perturbed rollouts of all T steps in one batch.

        With pose coordinates a body that stays clear of every other body and wall throughout the
        nominal step (`engaged`) gets the identity column without rollouts: shifting a free or
        resting body on the homogeneous table shifts where it ends by the same amount, and the
        eps-perturbations of the others cannot reach it. In free-space steps this leaves only the
        6 control rollouts (tested equal to the dense differences).
        """
        T, n, nu, eps = len(U), self.n, self.nu, self.eps
        # Control perturbations stay inside the ctrlrange (MuJoCo clamps beyond it): one-sided at a limit.
        u_hi = np.minimum(U + eps, self.u_max)
        u_lo = np.maximum(U - eps, -self.u_max)
        engaged = self.engaged(X, U) if (self.coords == "pose" and not self.dense) else np.ones((T, len(self._col_body_ids)), bool)
        starts, controls, cols = [], [], []
        for t in range(T):
            starts.append(X[t])
            controls.append(U[t])
            cols.append([j for j in range(n) if engaged[t, self._col_body[j]]])
            for j in cols[t]:
                e = np.zeros(n)
                e[j] = eps
                starts += [self.perturb(X[t], e), self.perturb(X[t], -e)]
                controls += [U[t], U[t]]
            for j in range(nu):
                hi, lo = U[t].copy(), U[t].copy()
                hi[j], lo[j] = u_hi[t, j], u_lo[t, j]
                starts += [X[t], X[t]]
                controls += [hi, lo]
        final = self._final_states(np.stack(starts), np.stack(controls))
        A = np.empty((T, n, n))
        B = np.empty((T, n, nu))
        i = 0
        for t in range(T):
            k = 1 + 2 * (len(cols[t]) + nu)
            block = final[i : i + k]
            i += k
            base = block[0]
            d = np.stack([self.diff(block[r], base) for r in range(1, k)], axis=1)
            A[t] = np.eye(n)
            m = 2 * len(cols[t])
            A[t][:, cols[t]] = (d[:, 0:m:2] - d[:, 1:m:2]) / (2 * eps)
            span = np.maximum(u_hi[t] - u_lo[t], 1e-12)
            B[t] = (d[:, m::2] - d[:, m + 1 :: 2]) / span
        return A, B

    def _final_states(self, X: np.ndarray, U: np.ndarray, all_substeps: bool = False) -> np.ndarray:
        """(qpos, qvel) after one control step from each X[i] under U[i], batched through `mujoco.rollout`."""
        from mujoco import rollout

        init = np.stack([self._physics_state(x) for x in X])
        ctrl = np.repeat(U[:, None, :], self.fd_substeps, axis=1)
        states, _ = rollout.rollout(self.fd_model, self._datas, init, ctrl)
        states = states[..., 1 : 1 + self.nq + self.nv]  # FULLPHYSICS: time, qpos, qvel, ...
        return states if all_substeps else states[:, -1]

    def engaged(self, X: np.ndarray, U: np.ndarray, every: int | None = None) -> np.ndarray:
        """[T, 4] bool: does body b (hand, target, cube 2, cube 3) come within `contact_margin` of another
        body or a wall at any `every`-th substep (default: every 10 ms) of the nominal step from X[t] under U[t]?"""
        every = every or max(1, int(round(0.01 / self.fd_model.opt.timestep)))
        traj = self._final_states(X, U, all_substeps=True)  # [T, fd_substeps, nq + nv]
        out = np.zeros((len(X), len(self._col_body_ids)), dtype=bool)
        # A sliding cube counts as engaged too: its box-on-table friction (pyramidal cones in the box's
        # frame) is not rotation invariant, so its yaw column is measurably not the identity (1.1 seen).
        speed = np.abs(traj[:, :, self.nq + self._pose_dofs[1:]]).max(axis=(1, 3))  # [T, 3 cubes]
        out[:, 1:] = speed > 0.02  # m/s or rad/s; slower creep keeps its identity column to ~1e-2 (tested)
        m, d = self._probe_model, self._probe
        for t in range(len(X)):
            for q in [X[t][: self.nq], *traj[t, every - 1 :: every, : self.nq]]:
                d.qpos[:] = q
                mujoco.mj_kinematics(m, d)
                mujoco.mj_collision(m, d)
                geoms = d.contact.geom[: d.ncon]
                geoms = geoms[(geoms != self.table_geom).all(axis=1)]  # the table's support is shift-invariant
                slots = self._geom_slot[geoms.ravel()]
                out[t, slots[slots >= 0]] = True
        return out

    def _physics_state(self, x):
        d = self._datas[0]
        mujoco.mj_resetData(self.fd_model, d)
        d.qpos[:] = x[: self.nq]
        d.qvel[:] = x[self.nq :]
        out = np.empty(mujoco.mj_stateSize(self.fd_model, self._spec))
        mujoco.mj_getState(self.fd_model, d, out, self._spec)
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
    (Those measurements predate the env's nominal pair friction in iLQR's model. On the 61-step Env 1
    plan with it, the plan solve ends with the target 6 cm from the goal from x_I and gains up to
    324 m/s per m: they saturate the hand at any cm-scale deviation. The weights are not re-tuned.)
    """
    weights = [cfg.w_hand, cfg.w_target, cfg.w_cubes, cfg.w_cubes]
    pose = np.concatenate([[w / 0.01**2, w / 0.01**2, cfg.w_yaw * w / 0.1**2] for w in weights])
    rates = np.full(len(pose), cfg.w_velocity / 0.1**2)
    q = pose if dynamics.coords == "pose" else np.concatenate([pose, rates])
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
