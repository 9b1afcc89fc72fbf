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
    seconds: float
    linearize_seconds: float  # part of `seconds` spent in dynamics.linearize
    regularization: float
    u_min: np.ndarray | None = None
    u_max: np.ndarray | None = None
    diff: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = field(default=None, repr=False)

    @property
    def seconds_per_iteration(self) -> float:
        return self.seconds / max(1, self.iterations)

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


def backward_pass(A, B, cost: QuadraticCost, dX: np.ndarray, dU: np.ndarray, mu: float, U=None, u_min=None, u_max=None, reg: str = "control"):
    """Riccati sweep of the local LQR problem; returns (k [T, nu], K [T, nu, n]) or None if Q_uu is not PD.

    `dX` [T+1, n] and `dU` [T, nu] are the current trajectory's errors to the references, so the
    cost's gradients are Q dx and R du. `reg` = "control" adds mu*I to Q_uu (large mu: a small
    gradient step with small gains, which always finds descent if the gradient is right);
    "state" is Tassa's mu*I on V_xx inside Q_uu and Q_ux (keeps the new trajectory near the old
    one in state space, but its gains tend to dead-beat ones as mu grows).
    With control bounds (and the current controls `U`) the feedforward step solves the box QP
    of Tassa, Mansard & Todorov (2014), and the gains of the controls it clamps are zero: clipping
    alone in the forward pass stalls iLQR wherever the optimum saturates a bound.
    """
    T = len(A)
    nu = B.shape[2]
    n = A.shape[1]
    k = np.zeros((T, nu))
    K = np.zeros((T, nu, n))
    Vx = cost.Q_f @ dX[T]
    Vxx = cost.Q_f.copy()
    for t in range(T - 1, -1, -1):
        At, Bt = A[t], B[t]
        Qx = cost.Q[t] @ dX[t] + At.T @ Vx
        Qu = cost.R[t] @ dU[t] + Bt.T @ Vx
        Qxx = cost.Q[t] + At.T @ Vxx @ At
        if reg == "state":
            Vreg = Vxx + mu * np.eye(n)
            Quu = cost.R[t] + Bt.T @ Vreg @ Bt
            Qux = Bt.T @ Vreg @ At
        else:
            Quu = cost.R[t] + Bt.T @ Vxx @ Bt + mu * np.eye(nu)
            Qux = Bt.T @ Vxx @ At
        Quu = 0.5 * (Quu + Quu.T)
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
        # Value function update (the form that stays consistent when Quu is regularised).
        Qux_plain = Bt.T @ Vxx @ At
        Quu_plain = cost.R[t] + Bt.T @ Vxx @ Bt
        Vx = Qx + Kt.T @ Quu_plain @ kt + Kt.T @ Qu + Qux_plain.T @ kt
        Vxx = Qxx + Kt.T @ Quu_plain @ Kt + Kt.T @ Qux_plain + Qux_plain.T @ Kt
        Vxx = 0.5 * (Vxx + Vxx.T)
    return k, K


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
    mu_max: float = 1e10,
    alphas: tuple[float, ...] = tuple(0.5**i for i in range(10)),
    callback: Callable[[int, float, float], None] | None = None,
    regularization: str = "control",
) -> ILQRResult:
    """Optimise the controls from `u_init` [T, nu] for `cost` from state `x0`.

    Each iteration linearises the dynamics along the current trajectory, runs a regularised
    backward pass and a backtracking line search over `alphas` on the feedforward term; a step is
    accepted only if it lowers the cost (so accepted costs decrease monotonically). Converged when
    an accepted step lowers the cost by less than `tol` relative to the cost, or when the largest
    feedforward update is below 1e-9 (a stationary point). Control bounds are enforced by
    clipping in the forward pass plus a box QP in the backward pass. `regularization` is "control"
    or "state" (see `backward_pass`). `callback(iteration, cost, mu)` is called after every iteration.
    """
    t_start = time.perf_counter()
    u_min = None if u_min is None else np.asarray(u_min, dtype=np.float64)
    u_max = None if u_max is None else np.asarray(u_max, dtype=np.float64)
    U = _clip(np.array(u_init, dtype=np.float64), u_min, u_max)
    T = len(U)
    if T != cost.horizon:
        raise ValueError(f"u_init has {T} steps but the cost's horizon is {cost.horizon}")
    X = rollout(dynamics, x0, U)
    J = cost.total(dynamics, X, U)
    costs = [J]
    mu = mu_init
    lin_s = 0.0
    converged, reason = False, "max_iterations"
    k = np.zeros_like(U)
    K = None
    it = 0
    for it in range(1, max_iterations + 1):
        t0 = time.perf_counter()
        A, B = linearize_all(dynamics, X, U)
        lin_s += time.perf_counter() - t0
        dX = np.stack([_diff(dynamics, X[t], cost.x_ref[t]) for t in range(T + 1)])
        dU = U - cost.u_ref
        accepted = False
        while not accepted:
            bp = backward_pass(A, B, cost, dX, dU, mu, U, u_min, u_max, regularization)
            if bp is None:  # Quu not positive definite: regularise harder
                mu = max(mu * 10.0, 1e-6)
                if mu > mu_max:
                    break
                continue
            k, K = bp
            if np.max(np.abs(k)) < 1e-9:
                converged, reason, accepted = True, "stationary", True
                break
            for alpha in alphas:
                Xn, Un = _forward(dynamics, X, U, k, K, alpha, u_min, u_max)
                Jn = cost.total(dynamics, Xn, Un)
                if np.isfinite(Jn) and Jn < J:
                    accepted = True
                    break
            if accepted:
                rel = (J - Jn) / max(abs(J), 1e-12)
                X, U, J = Xn, Un, Jn
                costs.append(J)
                mu = mu / 10.0 if mu > 1e-9 else 0.0
                # A small decrease only means convergence for a full Newton step of a lightly
                # regularised model; a damped step is small because of the damping.
                if rel < tol and alpha == alphas[0] and mu < 1e-3:
                    converged, reason = True, "relative_decrease_below_tol"
                break
            mu = max(mu * 100.0, 1e-6)  # no step lowered the cost: trust the local model much less
            if mu > mu_max:
                break
        if callback is not None:
            callback(it, J, mu)
        if not accepted:
            # Even a tiny, heavily damped step raises the cost: stalled in a (possibly rough) local minimum.
            converged, reason = False, "stalled_no_descent"
            break
        if converged:
            break
    if reason in ("max_iterations", "relative_decrease_below_tol"):  # not after a stall: (X, U) unchanged
        # The last accepted step moved the trajectory: linearise around the final one.
        t0 = time.perf_counter()
        A, B = linearize_all(dynamics, X, U)
        lin_s += time.perf_counter() - t0
        dX = np.stack([_diff(dynamics, X[t], cost.x_ref[t]) for t in range(T + 1)])
    if reason != "stationary":
        # The gains must be the LQR gains of the final trajectory, with as little regularisation as works.
        m, bp = 0.0, None
        while bp is None and m <= mu_max:
            bp = backward_pass(A, B, cost, dX, U - cost.u_ref, m, U, u_min, u_max, regularization)
            m = max(10 * m, mu_init)
        if bp is not None:
            k, K = bp
    if K is None:
        K = np.zeros((T, U.shape[1], len(dX[0])))
    return ILQRResult(
        X=X, U=U, K=K, k=k, cost=J, costs=costs, iterations=it, converged=converged, reason=reason,
        seconds=time.perf_counter() - t_start, linearize_seconds=lin_s, regularization=mu,
        u_min=u_min, u_max=u_max, diff=getattr(dynamics, "diff", None),
    )


def _forward(dynamics, X, U, k, K, alpha, u_min, u_max):
    Xn = [X[0]]
    Un = np.empty_like(U)
    for t in range(len(U)):
        u = U[t] + alpha * k[t] + K[t] @ _diff(dynamics, Xn[t], X[t])
        Un[t] = _clip(u, u_min, u_max)
        Xn.append(np.asarray(dynamics.step(Xn[t], Un[t], t), dtype=np.float64))
    return np.stack(Xn), Un
