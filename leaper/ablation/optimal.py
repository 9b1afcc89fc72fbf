"""The optimal policy pi* of CartPole from the shared iLQR, and the optimal state distribution O it visits.

pi* is iLQR's locally optimal controller around the trajectory that moves the cart from x_I to
x_G and ends with the pole up, at rest: u_t = U[t] + K[t] (s - X[t]), clipped to the force limit
(`leaper.control.ilqr.ILQRResult.control`). Its time-varying feedback gains make it a policy for
every start in S, not one open-loop plan: O is the set of states it visits from many S draws.

Linearisation is by complex-step differentiation of the analytic RK4 step,
    df/dx_j = Im f(x + i h e_j) / h,   h = 1e-30,
which has no subtractive cancellation, so the Jacobians are exact to machine precision (finite
differences lose about half the digits): on this system iLQR's local model is the true one.
"""

from __future__ import annotations

import numpy as np

from leaper.ablation.config import OptimalPolicyConfig
from leaper.ablation.distributions import OptimalStates
from leaper.control.ilqr import ILQRResult, QuadraticCost, ilqr
from leaper.envs.cartpole import CartPoleDynamics, CartPoleEnv
from leaper.errors import LeaperError

_COMPLEX_STEP = 1e-30


class CartPoleILQRDynamics:
    """CartPole's one-step map in the `leaper.control.ilqr.Dynamics` protocol."""

    def __init__(self, dynamics: CartPoleDynamics):
        self.f = dynamics

    def step(self, x: np.ndarray, u: np.ndarray, t: int) -> np.ndarray:
        return self.f(x, u)

    def linearize(self, x: np.ndarray, u: np.ndarray, t: int) -> tuple[np.ndarray, np.ndarray]:
        """Exact Jacobians (A, B) by complex steps: all 4 + 1 perturbations in one batched call."""
        n, m = len(x), len(u)
        eye = np.eye(n + m) * (1j * _COMPLEX_STEP)
        xs = np.asarray(x, dtype=np.complex128) + eye[:, :n]
        us = np.asarray(u, dtype=np.complex128) + eye[:, n:]
        # Unclipped: np.clip is undefined on complex numbers, and iLQR only linearises at controls
        # it has already clipped into the bounds.
        jac = (self.f.integrate(xs, us[..., 0]).imag / _COMPLEX_STEP).T  # [n, n + m]
        return jac[:, :n], jac[:, n:]


def solve_optimal_policy(env: CartPoleEnv, cfg: OptimalPolicyConfig) -> ILQRResult:
    """pi*: iLQR from x_I (the centre of S) to the goal state (x_G, 0, 0, 0)."""
    T = env.horizon
    goal_state = np.array([env.cfg.goal_x, 0.0, 0.0, 0.0])
    cost = QuadraticCost(
        Q=np.diag(cfg.q_running), R=np.array([[cfg.r]]), Q_f=np.diag(cfg.q_final),
        x_ref=np.tile(goal_state, (T + 1, 1)), u_ref=np.zeros((T, 1)),
    )
    high = env.action_high.astype(np.float64)
    return ilqr(
        CartPoleILQRDynamics(env.dynamics), cost, env.start_state, np.zeros((T, 1)),
        max_iterations=cfg.iterations, tol=cfg.tol, u_min=-high, u_max=high,
    )


def optimal_actions(result: ILQRResult, t: int, states: np.ndarray) -> np.ndarray:
    """pi*(s, t) for a batch of states [B, 4]: `result.control` vectorised (tested equal to it)."""
    t = min(int(t), len(result.U) - 1)
    u = result.U[t] + (np.asarray(states) - result.X[t]) @ result.K[t].T
    return np.clip(u, result.u_min, result.u_max)


def rollout_optimal_policy(env: CartPoleEnv, result: ILQRResult, starts: np.ndarray) -> np.ndarray:
    """Trajectories [N, T+1, 4] of pi* from the given start states (closed loop, batched)."""
    s = np.asarray(starts, dtype=np.float64)
    traj = [s]
    for t in range(env.horizon):
        s = env.dynamics(s, optimal_actions(result, t, s))
        traj.append(s)
    return np.stack(traj, axis=1)


def optimal_state_distribution(env: CartPoleEnv, cfg: OptimalPolicyConfig, rng: np.random.Generator) -> tuple[OptimalStates, ILQRResult]:
    """O: states of `cfg.rollouts` pi* rollouts from S. Fails loudly if pi* does not solve the task."""
    result = solve_optimal_policy(env, cfg)
    traj = rollout_optimal_policy(env, result, env.sample_start(rng, cfg.rollouts))
    optimal = OptimalStates(trajectories=traj, success=env.successful(traj))
    if optimal.success_rate < 0.9:
        raise LeaperError(
            f"iLQR's pi* reaches the goal in only {optimal.success_rate:.0%} of rollouts from S "
            f"(iLQR: {result.reason} after {result.iterations} iterations): O would not be optimal; "
            "adjust ablate.optimal weights or the env's force limit/horizon"
        )
    return optimal, result
