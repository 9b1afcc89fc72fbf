"""iLQR (Li & Todorov 2004; regularisation and line search as in Tassa, Erez & Todorov 2012).

One implementation, generic over the dynamics, shared by plan tracking in MuJoCo
(`leaper.control.mujoco_dynamics`) and the CartPole study's optimal state distribution O.

Dynamics are anything with two methods (the `Dynamics` protocol):
- `step(x, u, t) -> x_next`: one discrete control step from state `x` [nx] with control `u` [nu];
- `linearize(x, u, t) -> (A [n, n], B [n, nu])`: the Jacobians of `step` at (x, u).
Optionally `diff(x, y) -> dx [n]` (the tangent-space difference x - y) and
`linearize_trajectory(X [T+1, nx], U [T, nu]) -> (A [T, n, n], B [T, n, nu])` (batched). States may live on a
manifold (MuJoCo's free joints hold quaternions: nx = nq + nv but n = 2 nv); then `A`, `B`, the
cost and the feedback gains all act on tangent vectors `diff(x, x_bar)`. Without `diff`, n = nx.
`FunctionDynamics(step, linearize)` wraps two plain callables.

The cost is quadratic in tangent-space errors (`QuadraticCost`):
    J = sum_t 1/2 dx_t' Q_t dx_t + 1/2 du_t' R_t du_t  +  1/2 dx_T' Q_f dx_T,
    dx_t = diff(x_t, x_ref[t]),  du_t = u_t - u_ref[t].

`ilqr(dynamics, cost, x0, u_init, ...)` returns an `ILQRResult` whose locally optimal controller is
    u_t = U[t] + K[t] @ diff(x_t, X[t])            (time-varying feedback around the optimum),
clipped to the control bounds; `result.control(t, x)` evaluates it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np


class Dynamics(Protocol):
    def step(self, x: np.ndarray, u: np.ndarray, t: int) -> np.ndarray: ...

    def linearize(self, x: np.ndarray, u: np.ndarray, t: int) -> tuple[np.ndarray, np.ndarray]: ...


@dataclass
class FunctionDynamics:
    """Dynamics from two callables `step(x, u, t)` and `linearize(x, u, t) -> (A, B)` (Euclidean states)."""

    step_fn: Callable[[np.ndarray, np.ndarray, int], np.ndarray]
    linearize_fn: Callable[[np.ndarray, np.ndarray, int], tuple[np.ndarray, np.ndarray]]

    def step(self, x, u, t):
        return self.step_fn(x, u, t)

    def linearize(self, x, u, t):
        return self.linearize_fn(x, u, t)


def linearize_all(dynamics, X: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A [T, n, n], B [T, n, nu]) along a trajectory; uses `dynamics.linearize_trajectory(X, U)` if it has one (batched)."""
    batched = getattr(dynamics, "linearize_trajectory", None)
    if batched is not None:
        A, B = batched(X, U)
        return np.asarray(A), np.asarray(B)
    AB = [dynamics.linearize(X[t], U[t], t) for t in range(len(U))]
    return np.stack([a for a, _ in AB]), np.stack([b for _, b in AB])


def _diff(dynamics, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    d = getattr(dynamics, "diff", None)
    return d(x, y) if d is not None else np.asarray(x) - np.asarray(y)


@dataclass
class QuadraticCost:
    """Quadratic tracking cost around references `x_ref` [T+1, nx] and `u_ref` [T, nu].

    `Q` is [n, n] or per step [T, n, n]; `R` is [nu, nu] or [T, nu, nu]; `Q_f` [n, n] weighs the
    final state. Errors are tangent-space differences (see the module docstring).
    """

    Q: np.ndarray
    R: np.ndarray
    Q_f: np.ndarray
    x_ref: np.ndarray
    u_ref: np.ndarray

    def __post_init__(self):
        self.x_ref = np.asarray(self.x_ref, dtype=np.float64)
        self.u_ref = np.asarray(self.u_ref, dtype=np.float64)
        T = len(self.u_ref)
        if len(self.x_ref) != T + 1:
            raise ValueError(f"x_ref needs T+1 = {T + 1} states, got {len(self.x_ref)}")
        self.Q = _per_step(self.Q, T)
        self.R = _per_step(self.R, T)
        self.Q_f = np.asarray(self.Q_f, dtype=np.float64)

    @property
    def horizon(self) -> int:
        return len(self.u_ref)

    def total(self, dynamics, X: np.ndarray, U: np.ndarray) -> float:
        J = 0.0
        for t in range(len(U)):
            dx = _diff(dynamics, X[t], self.x_ref[t])
            du = U[t] - self.u_ref[t]
            J += 0.5 * (dx @ self.Q[t] @ dx + du @ self.R[t] @ du)
        dx = _diff(dynamics, X[-1], self.x_ref[-1])
        return float(J + 0.5 * dx @ self.Q_f @ dx)


def _per_step(M, T: int) -> np.ndarray:
    M = np.asarray(M, dtype=np.float64)
    return np.broadcast_to(M, (T, *M.shape)) if M.ndim == 2 else M


@dataclass
class ILQRResult:
    X: np.ndarray  # [T+1, nx] optimal state trajectory (rolled out through dynamics.step)
    U: np.ndarray  # [T, nu] optimal controls
    K: np.ndarray  # [T, nu, n] feedback gains on diff(x, X[t])
    k: np.ndarray  # [T, nu] last feedforward update (small at convergence)
    cost: float
    costs: list[float]  # cost after each accepted iteration, costs[0] = initial rollout
    iterations: int  # backward/forward passes run
    converged: bool
    reason: str  # why it stopped
    seconds: float  # wall clock
    linearize_seconds: float  # part of `seconds` spent in dynamics.linearize
    regularization: float
    Vxx: np.ndarray | None = None  # [T+1, n, n] cost-to-go Hessians of the final trajectory's LQR problem
    u_min: np.ndarray | None = None
    u_max: np.ndarray | None = None
    diff: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = field(default=None, repr=False)
    cpu_seconds: float = 0.0  # this process's CPU time during the solve (all threads): comparable across machine loads
    gaps: list[float] | None = None  # multiple shooting (`fddp`): the largest defect after each accepted iteration, [0] = initial

    @property
    def seconds_per_iteration(self) -> float:
        return self.seconds / max(1, self.iterations)

    def summary(self) -> dict:
        """How the solve went, for eval.json: iterations, cost decrease, why it stopped, time."""
        return {"iterations": self.iterations, "converged": self.converged, "reason": self.reason,
                "cost_initial": self.costs[0], "cost": self.cost,
                "cost_decrease": 1.0 - self.cost / self.costs[0] if self.costs[0] > 0 else 0.0,
                "seconds": self.seconds, "cpu_seconds": self.cpu_seconds, "linearize_seconds": self.linearize_seconds,
                **({"gap_initial": self.gaps[0], "gap_final": self.gaps[-1]} if self.gaps else {})}

    def control(self, t: int, x: np.ndarray) -> np.ndarray:
        """The time-varying feedback controller u = U[t] + K[t] (x - X[t]) (clipped); t >= T holds U[-1]."""
        t = min(int(t), len(self.U) - 1)
        dx = self.diff(x, self.X[t]) if self.diff is not None else np.asarray(x) - self.X[t]
        return _clip(self.U[t] + self.K[t] @ dx, self.u_min, self.u_max)


def _clip(u, lo, hi):
    if lo is None and hi is None:
        return u
    return np.clip(u, lo, hi)


def rollout(dynamics, x0: np.ndarray, U: np.ndarray) -> np.ndarray:
    """States [T+1, nx] of applying controls U [T, nu] from x0."""
    X = [np.asarray(x0, dtype=np.float64)]
    for t, u in enumerate(U):
        X.append(np.asarray(dynamics.step(X[-1], u, t), dtype=np.float64))
    return np.stack(X)


def backward_pass(A, B, cost: QuadraticCost, dX: np.ndarray, dU: np.ndarray, mu: float, U=None, u_min=None, u_max=None,
                  reg: str = "control", gaps: np.ndarray | None = None):
    """Riccati sweep of the local LQR problem; returns `BackwardPass` or None if a Q_uu is not positive definite.

    `dX` [T+1, n] and `dU` [T, nu] are the current trajectory's errors to the references, so the
    cost's gradients are Q dx and R du. Levenberg-Marquardt regularisation: `reg` = "control" adds
    mu*I to Q_uu (large mu: a short gradient step with small gains); "state" is Tassa's mu*I on
    V_xx inside Q_uu and Q_ux (keeps the new trajectory near the old one in state space).
    With control bounds (and the current controls `U`) the feedforward step solves the box QP
    of Tassa, Mansard & Todorov (2014), and the gains of the controls it clamps are zero: clipping
    alone in the forward pass stalls iLQR wherever the optimum saturates a bound.
    The expected cost change of the step alpha*k is alpha*dV1 + alpha^2*dV2 (the line search's yardstick).
    `gaps` [T+1, n] (multiple shooting, `fddp`): the defects f_0 = x0 - X[0], f_{t+1} = step(X[t], U[t]) - X[t+1];
    the linearised dynamics become dx_{t+1} = A dx_t + B du_t + f_{t+1}, so each node's value gradient is taken
    at the end of its gap (V_x + V_xx f, Mastalli et al. 2020). The trial step alpha closes alpha of every gap
    (dx_0 = alpha f_0, dx_{t+1} = A dx_t + B du_t + alpha f_{t+1}, du = alpha k + K dx), so on the local model dx
    and du are alpha times one linear rollout: the expected change is exactly alpha*dV1 + alpha^2*dV2 with dV1, dV2 from
    that rollout (`_gap_model`), known before the trial (tested exact on a linear-quadratic problem for alpha < 1 too).
    """
    T = len(A)
    nu = B.shape[2]
    n = A.shape[1]
    k = np.zeros((T, nu))
    K = np.zeros((T, nu, n))
    Vx = cost.Q_f @ dX[T]
    Vxx = cost.Q_f.copy()
    Vxx_all = np.empty((T + 1, n, n))
    Vxx_all[T] = Vxx
    if gaps is not None:
        Vx = Vx + Vxx @ gaps[T]
    dV1 = dV2 = 0.0
    quu_scale = 0.0
    for t in range(T - 1, -1, -1):
        At, Bt = A[t], B[t]
        Qx = cost.Q[t] @ dX[t] + At.T @ Vx
        Qu = cost.R[t] @ dU[t] + Bt.T @ Vx
        Qxx = cost.Q[t] + At.T @ Vxx @ At
        Quu_plain = cost.R[t] + Bt.T @ Vxx @ Bt
        Qux_plain = Bt.T @ Vxx @ At
        if reg == "state":
            Quu = Quu_plain + mu * Bt.T @ Bt
            Qux = Qux_plain + mu * Bt.T @ At
        else:
            Quu = Quu_plain + mu * np.eye(nu)
            Qux = Qux_plain
        Quu = 0.5 * (Quu + Quu.T)
        quu_scale += float(np.trace(Quu_plain)) / (nu * T)
        try:
            L = np.linalg.cholesky(Quu)
        except np.linalg.LinAlgError:
            return None
        if U is None or (u_min is None and u_max is None):
            kt = -_chol_solve(L, Qu)
            Kt = -_chol_solve(L, Qux)
        else:
            lo = -np.inf if u_min is None else u_min - U[t]
            hi = np.inf if u_max is None else u_max - U[t]
            kt, free = box_qp(Quu, Qu, lo, hi, -_chol_solve(L, Qu))
            Kt = np.zeros((nu, n))
            if free.any():
                Kt[free] = -np.linalg.solve(Quu[np.ix_(free, free)], Qux[free])
        k[t], K[t] = kt, Kt
        dV1 += float(kt @ Qu)
        dV2 += float(0.5 * kt @ Quu_plain @ kt)
        # Value function update with the unregularised Q's (Tassa et al. 2012, eq. 11): it stays the
        # value of the policy (k, K) even when mu shaped that policy.
        Vx = Qx + Kt.T @ Quu_plain @ kt + Kt.T @ Qu + Qux_plain.T @ kt
        Vxx = Qxx + Kt.T @ Quu_plain @ Kt + Kt.T @ Qux_plain + Qux_plain.T @ Kt
        Vxx = 0.5 * (Vxx + Vxx.T)
        Vxx_all[t] = Vxx
        if gaps is not None:
            Vx = Vx + Vxx @ gaps[t]
    if gaps is not None:
        dV1, dV2 = _gap_model(A, B, cost, dX, dU, k, K, gaps)
    return BackwardPass(k, K, dV1, dV2, Vxx_all, quu_scale)


def _gap_model(A, B, cost: QuadraticCost, dX, dU, k, K, gaps) -> tuple[float, float]:
    """(dV1, dV2) of the policy (k, K) on the local model with gaps: the rollout xi_0 = f_0, xi_{t+1} = A xi + B eta + f_{t+1},
    eta = k + K xi is the step per unit alpha, so J(alpha) - J = alpha * (gradient . (xi, eta)) + alpha^2 * (its quadratic form)."""
    xi = gaps[0].copy()
    lin = quad = 0.0
    for t in range(len(k)):
        eta = k[t] + K[t] @ xi
        lin += float((cost.Q[t] @ dX[t]) @ xi + (cost.R[t] @ dU[t]) @ eta)
        quad += 0.5 * float(xi @ cost.Q[t] @ xi + eta @ cost.R[t] @ eta)
        xi = A[t] @ xi + B[t] @ eta + gaps[t + 1]
    lin += float((cost.Q_f @ dX[-1]) @ xi)
    quad += 0.5 * float(xi @ cost.Q_f @ xi)
    return lin, quad


@dataclass
class BackwardPass:
    k: np.ndarray  # [T, nu] feedforward step
    K: np.ndarray  # [T, nu, n] feedback gains
    dV1: float  # expected cost change, linear term (< 0 at a descent direction)
    dV2: float  # expected cost change, quadratic term
    Vxx: np.ndarray  # [T+1, n, n] Hessians of the cost-to-go (a receding horizon's terminal weight)
    quu_scale: float  # mean diagonal of the unregularised Q_uu: the curvature mu is measured against

    def expected(self, alpha: float) -> float:
        """Predicted J(new) - J(old) of the step alpha*k (with gaps: of the step that also closes alpha of each gap)."""
        return alpha * self.dV1 + alpha**2 * self.dV2


def box_qp(H, g, lo, hi, k0, iterations: int = 50):
    """min 1/2 k'Hk + g'k  s.t. lo <= k <= hi (H positive definite) by projected Newton; returns (k, free mask)."""
    k = np.clip(k0, lo, hi)
    f = lambda v: 0.5 * v @ H @ v + g @ v
    free = np.ones(len(g), dtype=bool)
    for _ in range(iterations):
        grad = g + H @ k
        clamped = ((k <= lo) & (grad > 0)) | ((k >= hi) & (grad < 0))
        free = ~clamped
        if not free.any():
            break
        step = np.zeros_like(k)
        step[free] = -np.linalg.solve(H[np.ix_(free, free)], grad[free])
        f0, alpha = f(k), 1.0
        while alpha > 1e-10:
            kn = np.clip(k + alpha * step, lo, hi)
            if f(kn) <= f0 + 1e-4 * grad @ (kn - k):  # Armijo on the projected arc
                break
            alpha *= 0.5
        else:
            break
        done = np.max(np.abs(kn - k)) < 1e-12
        k = kn
        if done:
            break
    grad = g + H @ k
    free = ~(((k <= lo) & (grad > 0)) | ((k >= hi) & (grad < 0)))
    return k, free


def _chol_solve(L, b):
    return np.linalg.solve(L.T, np.linalg.solve(L, b))


def ilqr(
    dynamics: Dynamics,
    cost: QuadraticCost,
    x0: np.ndarray,
    u_init: np.ndarray,
    max_iterations: int = 30,
    tol: float = 1e-4,
    u_min: np.ndarray | None = None,
    u_max: np.ndarray | None = None,
    mu_init: float = 1e-6,
    mu_min: float = 1e-6,
    mu_max: float = 1e10,
    alphas: tuple[float, ...] = (1.0, 0.5, 0.25, 0.1, 0.03, 0.01),
    armijo: float = 1e-4,
    grad_tol: float = 1e-7,
    max_seconds: float | None = None,
    callback: Callable[[int, float, float], None] | None = None,
    regularization: str = "control",
) -> ILQRResult:
    """Optimise the controls from `u_init` [T, nu] for `cost` from state `x0`.

    Each iteration linearises the dynamics along the current trajectory, runs a regularised
    backward pass and a backtracking line search over `alphas` (Tassa, Erez & Todorov 2012):
    - Levenberg-Marquardt mu (on Q_uu or V_xx, see `backward_pass`): raised when a Q_uu is not
      positive definite (the quadratic schedule of Tassa et al.: the factor grows 1.6x per
      consecutive change) or 10x (from 1 % of Q_uu's scale) when no step is accepted, lowered
      after every accepted step;
    - a step alpha is accepted when its actual decrease is at least `armijo` times the decrease the
      local model expects, J_old - J_new >= -armijo * (alpha dV1 + alpha^2 dV2) > 0 (Armijo-type),
      so accepted costs decrease monotonically and a step the model mispredicts is rejected.
    Stops with `reason`:
    - "converged": an accepted full-Newton step (alpha = 1) lowered the cost by less than `tol`
      relative to it, or the model expects less than that from a full step at mu <= mu_min;
    - "stationary": the feedforward step is below `grad_tol` relative to the controls (a stationary point);
    - "stalled_no_descent": mu passed `mu_max` (or a million times Q_uu's scale) without an accepted
      step (a rough or wrong local model);
    - "max_iterations" or "time_limit" (`max_seconds`): stopped before convergence.
    Control bounds are enforced by clipping in the forward pass plus a box QP in the backward pass.
    `callback(iteration, cost, mu)` is called after every iteration.
    """
    t_start, cpu_start = time.perf_counter(), time.process_time()
    U, u_min, u_max = _bounded_controls(u_init, u_min, u_max)
    T = len(U)
    if T != cost.horizon:
        raise ValueError(f"u_init has {T} steps but the cost's horizon is {cost.horizon}")
    X = rollout(dynamics, x0, U)
    J = cost.total(dynamics, X, U)
    costs = [J]
    mu, delta = max(mu_init, 0.0), 1.0
    lin_s = 0.0
    reason = "max_iterations"
    bp = None
    fresh = False  # does (A, B) belong to the current (X, U)?
    it = 0
    for it in range(1, max_iterations + 1):
        if max_seconds is not None and time.perf_counter() - t_start > max_seconds:
            it -= 1
            reason = "time_limit"
            break
        A, B, seconds = _linearize_timed(dynamics, X, U)
        lin_s += seconds
        fresh = True
        dX = _errors(dynamics, cost, X)
        dU = U - cost.u_ref
        accepted = False
        while True:
            bp = backward_pass(A, B, cost, dX, dU, mu, U, u_min, u_max, regularization)
            if bp is None:  # a Q_uu is not positive definite: regularise harder
                mu, delta = _increase(mu, delta, mu_min)
                if mu > mu_max:
                    break
                continue
            if np.max(np.abs(bp.k)) < grad_tol * (1.0 + np.max(np.abs(U))):
                reason = "stationary"
                break
            # The (barely regularised) model expects less than tol from a full step: take it if it helps, then stop.
            small = mu <= mu_min and -bp.expected(1.0) < tol * max(abs(J), 1e-12)
            for alpha in alphas[:1] if small else alphas:
                Xn, Un, _ = _forward(dynamics, X, U, bp.k, bp.K, alpha, u_min, u_max)
                Jn = cost.total(dynamics, Xn, Un)
                expected = -bp.expected(alpha)
                if np.isfinite(Jn) and Jn < J and (J - Jn >= armijo * expected or expected <= 0):
                    accepted = True
                    break
            if small:
                reason = "converged"
                break
            if accepted:
                break
            # No step passed: trust the local model less, from 1 % of its curvature up by 10x a round
            # (each round costs len(alphas) rollouts; Tassa's slow ramp from mu_min took ~25 rounds).
            mu, delta = max(10.0 * mu, 1e-2 * bp.quu_scale, mu_min), max(delta, 1.0)
            if mu > min(mu_max, 1e6 * bp.quu_scale):
                break  # steps a millionth of Newton's still fail: nothing left to find here
            if max_seconds is not None and time.perf_counter() - t_start > max_seconds:
                reason = "time_limit"
                break
        if reason == "time_limit":
            if callback is not None:
                callback(it, J, mu)
            break
        if reason == "stationary" or (reason == "converged" and not accepted):
            if callback is not None:
                callback(it, J, mu)
            break
        if not accepted:
            reason = "stalled_no_descent"  # even a tiny, heavily damped step fails: a rough local minimum or a wrong model
            if callback is not None:
                callback(it, J, mu)
            break
        rel = (J - Jn) / max(abs(J), 1e-12)
        X, U, J = Xn, Un, Jn
        fresh = False
        costs.append(J)
        mu, delta = _decrease(mu, delta, mu_min)
        if callback is not None:
            callback(it, J, mu)
        if reason == "converged" or (rel < tol and alpha == alphas[0]):
            reason = "converged"
            break
    if not fresh:
        # The last accepted step moved the trajectory: the gains must be those of the final one.
        A, B, seconds = _linearize_timed(dynamics, X, U)
        lin_s += seconds
    return _result(dynamics, cost, X, U, A, B, J, costs, it, reason, mu, mu_min, mu_max, u_min, u_max, regularization,
                   t_start, cpu_start, lin_s)


def _result(dynamics, cost, X, U, A, B, J, costs, it, reason, mu, mu_min, mu_max, u_min, u_max, regularization,
            t_start, cpu_start, lin_s) -> ILQRResult:
    """The solve's `ILQRResult`, with the feedback gains of the final trajectory (A, B linearised along it)."""
    T = len(U)
    dX = _errors(dynamics, cost, X)
    # Gains: the LQR gains of the final trajectory at the solve's final mu (0 after a converged solve:
    # the exact LQR gains). A model the line search did not trust for its own steps should not drive
    # the feedback either: on Env 2's plan its mu = 0 gains (up to 640 m/s per m) turned open-loop's
    # 7/16 successes into 0/16.
    m, final = mu, None
    while final is None and m <= mu_max:
        final = backward_pass(A, B, cost, dX, U - cost.u_ref, m, U, u_min, u_max, regularization)
        m = max(10 * m, mu_min)
    k = final.k if final is not None else np.zeros_like(U)
    K = final.K if final is not None else np.zeros((T, U.shape[1], dX.shape[1]))
    return ILQRResult(
        X=X, U=U, K=K, k=k, cost=J, costs=costs, iterations=it, converged=reason in ("converged", "stationary"), reason=reason,
        seconds=time.perf_counter() - t_start, linearize_seconds=lin_s, regularization=mu,
        Vxx=None if final is None else final.Vxx, u_min=u_min, u_max=u_max, diff=getattr(dynamics, "diff", None),
        cpu_seconds=time.process_time() - cpu_start,
    )


def _linearize_timed(dynamics, X: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    t0 = time.perf_counter()
    A, B = linearize_all(dynamics, X, U)
    return A, B, time.perf_counter() - t0


def _bounded_controls(u_init, u_min, u_max) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The initial controls clipped to the bounds, and the bounds as arrays (None: unbounded)."""
    u_min = None if u_min is None else np.asarray(u_min, dtype=np.float64)
    u_max = None if u_max is None else np.asarray(u_max, dtype=np.float64)
    return _clip(np.array(u_init, dtype=np.float64), u_min, u_max), u_min, u_max


def _integrate(dynamics, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """x + dx for a tangent vector dx (`dynamics.perturb` on a manifold)."""
    p = getattr(dynamics, "perturb", None)
    return p(x, dx) if p is not None else np.asarray(x) + dx


def shooting_gaps(dynamics, x0: np.ndarray, X: np.ndarray, U: np.ndarray) -> np.ndarray:
    """The defects [T+1, n] of a multiple-shooting trajectory: f_0 = x0 - X[0], f_{t+1} = step(X[t], U[t]) - X[t+1]."""
    f = [_diff(dynamics, x0, X[0])]
    for t in range(len(U)):
        f.append(_diff(dynamics, np.asarray(dynamics.step(X[t], U[t], t), dtype=np.float64), X[t + 1]))
    return np.stack(f)


def fddp(
    dynamics: Dynamics,
    cost: QuadraticCost,
    x0: np.ndarray,
    u_init: np.ndarray,
    x_init: np.ndarray,
    max_iterations: int = 30,
    tol: float = 1e-4,
    u_min: np.ndarray | None = None,
    u_max: np.ndarray | None = None,
    mu_init: float = 1e-6,
    mu_min: float = 1e-6,
    mu_max: float = 1e10,
    alphas: tuple[float, ...] = tuple(0.5**i for i in range(10)),
    accept: float = 0.1,
    accept_increase: float = 2.0,
    gap_tol: float = 1e-9,
    grad_tol: float = 1e-7,
    max_seconds: float | None = None,
    callback: Callable[[int, float, float], None] | None = None,
    regularization: str = "control",
) -> ILQRResult:
    """Multiple shooting: FDDP (Mastalli et al. 2020; the loop of Crocoddyl's SolverFDDP) from nodes `x_init` [T+1, nx], controls `u_init`.

    Single shooting (`ilqr`) starts from the rollout of `u_init`, whose cost on a long contact-rich
    plan is chaotic in the first controls; here the trajectory starts at the given nodes (the plan's
    states), the defects between each node's step and the next node are kept (`shooting_gaps`) and
    closed by the solve: a trial step alpha rolls out the feedback policy and leaves (1 - alpha) of
    each gap open, so a full step (alpha = 1) makes the trajectory dynamically feasible, after which
    this is iLQR with FDDP's line search. The cost is the nodes' cost. A step is accepted when its
    actual decrease is >= `accept` times the predicted one, or, where the model predicts an increase
    (closing gaps can cost), when the increase is <= `accept_increase` times the predicted one.
    mu is as in `ilqr` (raised 10x from 1 % of Q_uu's scale when nothing is accepted or only the
    shortest step is, lowered after a step > 0.5). Stops with the reasons of `ilqr`; "converged" needs a feasible
    trajectory, and a solve that ends with gaps open says "infeasible_<reason>" (its X are the nodes).
    """
    t_start, cpu_start = time.perf_counter(), time.process_time()
    U, u_min, u_max = _bounded_controls(u_init, u_min, u_max)
    X = np.array(x_init, dtype=np.float64)
    T = len(U)
    if T != cost.horizon or len(X) != T + 1:
        raise ValueError(f"u_init has {T} steps and x_init {len(X)} states, the cost's horizon is {cost.horizon} (needs T and T+1)")
    x0 = np.asarray(x0, dtype=np.float64)
    gaps = shooting_gaps(dynamics, x0, X, U)
    feasible = bool(np.max(np.abs(gaps)) < gap_tol)
    if feasible:
        X = rollout(dynamics, x0, U)  # the nodes are a rollout already: keep it exactly
    J = cost.total(dynamics, X, U)
    costs = [J]
    gap_history = [float(np.max(np.abs(gaps)))]
    mu, delta = max(mu_init, 0.0), 1.0
    lin_s, reason, it, fresh = 0.0, "max_iterations", 0, False  # fresh: (A, B) belong to the current (X, U)
    for it in range(1, max_iterations + 1):
        if max_seconds is not None and time.perf_counter() - t_start > max_seconds:
            it -= 1
            reason = "time_limit"
            break
        A, B, seconds = _linearize_timed(dynamics, X, U)
        lin_s += seconds
        fresh = True
        dX, dU = _errors(dynamics, cost, X), U - cost.u_ref
        g = None if feasible else gaps
        started_feasible = feasible
        bp = None
        while bp is None:
            bp = backward_pass(A, B, cost, dX, dU, mu, U, u_min, u_max, regularization, gaps=g)
            if bp is None:
                mu, delta = _increase(mu, delta, mu_min)
                if mu > mu_max:
                    break
        if bp is None:
            reason = "stalled_no_descent"
            break
        if feasible and np.max(np.abs(bp.k)) < grad_tol * (1.0 + np.max(np.abs(U))):
            reason = "stationary"
            break
        accepted = False
        for alpha in alphas:
            Xn, Un, gn = _forward(dynamics, X, U, bp.k, bp.K, alpha, u_min, u_max, x0=x0, gaps=g)
            Jn = cost.total(dynamics, Xn, Un)
            if not np.isfinite(Jn):
                continue
            predicted = -bp.expected(alpha)  # predicted decrease J - Jn
            if predicted > 0:
                ok = J - Jn >= accept * predicted
            else:  # closing the gaps may raise the cost: allow up to accept_increase times what the model predicts
                ok = J - Jn >= accept_increase * predicted
            if ok:
                accepted = True
                break
        if accepted:
            rel = (J - Jn) / max(abs(J), 1e-12)
            X, U, J = Xn, Un, Jn
            fresh = False
            feasible = feasible or alpha == 1.0
            gaps = np.zeros_like(gaps) if feasible else gn
            costs.append(J)
            gap_history.append(float(np.max(np.abs(gaps))))
            if alpha > 0.5:
                mu, delta = _decrease(mu, delta, mu_min)
        if not accepted or alpha == alphas[-1]:
            mu, delta = max(10.0 * mu, 1e-2 * bp.quu_scale, mu_min), max(delta, 1.0)
            if mu > min(mu_max, 1e6 * bp.quu_scale):
                reason = "stalled_no_descent"
                if callback is not None:
                    callback(it, J, mu)
                break
        if callback is not None:
            callback(it, J, mu)
        if started_feasible and accepted and alpha == 1.0 and (rel < tol or predicted < tol * max(abs(J), 1e-12)):
            reason = "converged"
            break
    if not feasible:
        reason = f"infeasible_{reason}"
    if not fresh:
        A, B, seconds = _linearize_timed(dynamics, X, U)
        lin_s += seconds
    r = _result(dynamics, cost, X, U, A, B, J, costs, it, reason, mu, mu_min, mu_max, u_min, u_max, regularization,
                t_start, cpu_start, lin_s)
    r.gaps = gap_history
    return r


_DELTA0 = 1.6  # Tassa et al. (2012): mu changes by a factor that itself grows 1.6x per consecutive change


def _increase(mu: float, delta: float, mu_min: float) -> tuple[float, float]:
    delta = max(_DELTA0, delta * _DELTA0)
    return max(mu_min, mu * delta), delta


def _decrease(mu: float, delta: float, mu_min: float) -> tuple[float, float]:
    delta = min(1.0 / _DELTA0, delta / _DELTA0)
    mu = mu * delta
    return (mu if mu > mu_min else 0.0), delta


def _errors(dynamics, cost: QuadraticCost, X: np.ndarray) -> np.ndarray:
    return np.stack([_diff(dynamics, X[t], cost.x_ref[t]) for t in range(len(X))])


def _forward(dynamics, X, U, k, K, alpha, u_min, u_max, x0=None, gaps=None):
    """Roll out u = U + alpha k + K (x - X) from `x0` (default X[0]); returns (Xn, Un, new gaps). Single shooting
    (`gaps` None): the new gaps are None. Multiple shooting: each node is left (1 - alpha) of its gap short of its
    step's end, and the new gaps are those defects."""
    Xn, Un, fn = [], np.empty_like(U), []
    x_end = np.asarray(X[0] if x0 is None else x0, dtype=np.float64)
    for t in range(len(U) + 1):
        x = x_end if gaps is None or alpha == 1.0 else _integrate(dynamics, x_end, (alpha - 1.0) * gaps[t])
        Xn.append(x)
        if gaps is not None:
            fn.append(_diff(dynamics, x_end, x))
        if t == len(U):
            break
        Un[t] = _clip(U[t] + alpha * k[t] + K[t] @ _diff(dynamics, x, X[t]), u_min, u_max)
        x_end = np.asarray(dynamics.step(x, Un[t], t), dtype=np.float64)
    return np.stack(Xn), Un, (np.stack(fn) if gaps is not None else None)
