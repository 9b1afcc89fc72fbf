"""The generic iLQR: exact on linear-quadratic problems (scipy's Riccati solver), monotone on a nonlinear one."""

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from leaper.control.ilqr import FunctionDynamics, QuadraticCost, backward_pass, fddp, ilqr, rollout, shooting_gaps


def linear_system():
    # A lightly unstable double integrator with a cross-coupled input: a non-trivial Riccati solution.
    dt = 0.1
    A = np.array([[1.0, dt, 0.0], [0.05, 1.0, dt], [0.0, 0.0, 1.02]])
    B = np.array([[0.0, 0.0], [dt, 0.02], [0.01, dt]])
    Q = np.diag([1.0, 0.5, 0.2])
    R = np.diag([0.1, 0.3])
    return A, B, Q, R


def test_linear_system_gains_equal_the_discrete_riccati_lqr_gains():
    A, B, Q, R = linear_system()
    P = solve_discrete_are(A, B, Q, R)
    K_lqr = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)  # u = -K_lqr x
    T = 40
    dyn = FunctionDynamics(lambda x, u, t: A @ x + B @ u, lambda x, u, t: (A, B))
    # Terminal weight = the Riccati solution P makes the finite-horizon gains stationary at K_lqr.
    cost = QuadraticCost(Q=Q, R=R, Q_f=P, x_ref=np.zeros((T + 1, 3)), u_ref=np.zeros((T, 2)))
    x0 = np.array([1.0, -0.5, 0.3])
    res = ilqr(dyn, cost, x0, np.zeros((T, 2)), max_iterations=10, tol=1e-10)
    assert res.converged
    for t in range(T):
        np.testing.assert_allclose(res.K[t], -K_lqr, rtol=1e-6, atol=1e-8)
    # The optimal trajectory is the closed-loop LQR trajectory, and its cost is x0' P x0 / 2.
    x = x0.copy()
    for t in range(T):
        np.testing.assert_allclose(res.U[t], -K_lqr @ x, atol=1e-6)
        x = A @ x + B @ res.U[t]
    assert res.cost == pytest.approx(0.5 * x0 @ P @ x0, rel=1e-6)
    # Linear dynamics + quadratic cost: one Newton step is exact, the second finds nothing to improve.
    assert res.costs[1] == pytest.approx(res.cost, rel=1e-9)
    assert res.iterations <= 3


class Pendulum:
    """A torque-limited damped pendulum (theta = 0 hanging down), Euler-discretised; analytic Jacobians."""

    dt, g, l, b = 0.05, 9.81, 1.0, 0.1

    def step(self, x, u, t):
        th, w = x
        acc = -self.g / self.l * np.sin(th) - self.b * w + u[0]
        return np.array([th + self.dt * w, w + self.dt * acc])

    def linearize(self, x, u, t):
        th, _ = x
        A = np.array([[1.0, self.dt], [-self.dt * self.g / self.l * np.cos(th), 1.0 - self.dt * self.b]])
        B = np.array([[0.0], [self.dt]])
        return A, B


def test_pendulum_swing_up_cost_decreases_monotonically_and_converges():
    T = 80
    dyn = Pendulum()
    x_ref = np.tile([np.pi, 0.0], (T + 1, 1))
    cost = QuadraticCost(Q=np.diag([0.1, 0.01]), R=np.array([[0.01]]), Q_f=np.diag([100.0, 10.0]),
                         x_ref=x_ref, u_ref=np.zeros((T, 1)))
    x0 = np.array([0.0, 0.0])
    u0 = np.full((T, 1), 0.5)
    seen = []
    res = ilqr(dyn, cost, x0, u0, max_iterations=200, tol=1e-7, u_min=[-5.0], u_max=[5.0],
               callback=lambda i, J, mu: seen.append(J))
    assert res.converged, res.reason
    assert np.all(np.diff(res.costs) <= 0), "accepted iterations must never raise the cost"
    assert res.cost < 0.05 * res.costs[0]
    assert abs(res.X[-1, 0] - np.pi) < 0.1 and abs(res.X[-1, 1]) < 0.5  # swung up
    assert np.all(np.abs(res.U) <= 5.0 + 1e-12)  # bounds respected
    np.testing.assert_allclose(res.X, rollout(dyn, x0, res.U))  # X is what U really does
    assert seen[-1] == pytest.approx(res.cost)


def test_feedback_gains_reject_a_perturbation_of_the_start_state():
    T = 80
    dyn = Pendulum()
    x_ref = np.tile([np.pi, 0.0], (T + 1, 1))
    cost = QuadraticCost(Q=np.diag([1.0, 0.1]), R=np.array([[0.01]]), Q_f=np.diag([100.0, 10.0]),
                         x_ref=x_ref, u_ref=np.zeros((T, 1)))
    res = ilqr(dyn, cost, np.array([np.pi - 0.3, 0.0]), np.zeros((T, 1)), max_iterations=100, tol=1e-8)
    x_open = x_closed = np.array([np.pi - 0.4, 0.2])  # a start the gains were not computed for
    for t in range(T):
        x_open = dyn.step(x_open, res.U[t], t)
        x_closed = dyn.step(x_closed, res.control(t, x_closed), t)
    err = lambda x: abs(x[0] - np.pi) + abs(x[1])
    assert err(x_closed) < 0.05 and err(x_closed) < 0.2 * err(x_open)


def test_horizon_mismatch_is_refused():
    A, B, Q, R = linear_system()
    dyn = FunctionDynamics(lambda x, u, t: A @ x + B @ u, lambda x, u, t: (A, B))
    cost = QuadraticCost(Q=Q, R=R, Q_f=Q, x_ref=np.zeros((11, 3)), u_ref=np.zeros((10, 2)))
    with pytest.raises(ValueError, match="horizon"):
        ilqr(dyn, cost, np.zeros(3), np.zeros((9, 2)))


# --- CartPole (the study's pi*): from zero controls to a verified optimum ------------------------
def cartpole_problem(start, T, q_running, q_final, r=1e-3):
    """The study's CartPole iLQR problem with explicit numbers (independent of the shipped defaults)."""
    from leaper.ablation.optimal import CartPoleILQRDynamics
    from leaper.envs.cartpole import CartPoleConfig, CartPoleDynamics

    cfg = CartPoleConfig(cart_mass=1.0, pole_mass=0.1, pole_half_length=1.0, force_max=10.0, control_dt=0.1, substeps=4, horizon=T)
    dyn = CartPoleILQRDynamics(CartPoleDynamics(cfg))
    goal = np.array([0.5, 0.0, 0.0, 0.0])
    cost = QuadraticCost(Q=np.diag(q_running), R=np.array([[r]]), Q_f=np.diag(q_final),
                         x_ref=np.tile(goal, (T + 1, 1)), u_ref=np.zeros((T, 1)))
    return dyn, cost, np.asarray(start, dtype=np.float64)


def projected_gradient(dyn, cost, x0, U, lo, hi, h=1e-6):
    """KKT residual of min_U J(rollout(U)) s.t. lo <= U <= hi, by central differences of the true cost."""
    J = lambda V: cost.total(dyn, rollout(dyn, x0, V), V)
    g = np.zeros(len(U))
    for i in range(len(U)):
        e = np.zeros_like(U)
        e[i, 0] = h
        g[i] = (J(U + e) - J(U - e)) / (2 * h)
    u = U[:, 0]
    g[(u >= hi - 1e-9) & (g < 0)] = 0.0  # pushing further out of the box is not a descent direction
    g[(u <= lo + 1e-9) & (g > 0)] = 0.0
    return g


@pytest.mark.parametrize("case", ["move_cart", "swing_up"])
def test_cartpole_from_zero_controls_reaches_a_stationary_optimum(case):
    if case == "move_cart":  # the study's pi*: cart from 0 to 0.5 m, pole kept up (optimum 1.5517, L-BFGS-B agrees)
        dyn, cost, x0 = cartpole_problem([0, 0, 0, 0], 30, [1, 0.1, 1, 0.1], [1000, 100, 1000, 100])
        grad_tol = 1e-5
    else:  # much harder and non-convex: pole hanging down, swung up and balanced at x = 0.5
        dyn, cost, x0 = cartpole_problem([0, 0, np.pi, 0], 40, [0, 0, 0, 0], [1000, 100, 1000, 100])
        grad_tol = 3e-3  # iLQR (Gauss-Newton) converges linearly here: tol 1e-6 leaves ~1e-3 per N
    T = cost.horizon
    g0 = np.abs(projected_gradient(dyn, cost, x0, np.zeros((T, 1)), -10.0, 10.0)).max()
    res = ilqr(dyn, cost, x0, np.zeros((T, 1)), max_iterations=200, tol=1e-6, u_min=[-10.0], u_max=[10.0])
    assert res.converged, res.reason
    assert np.all(np.diff(res.costs) <= 0)
    assert res.cost < 0.02 * res.costs[0]
    # A stationary point of the true (single-shooting) cost: no first-order descent left.
    g = np.abs(projected_gradient(dyn, cost, x0, res.U, -10.0, 10.0)).max()
    assert g < grad_tol and g < 1e-3 * g0, (res.cost, g, g0)
    x, _, theta, _ = res.X[-1]
    assert abs(x - 0.5) < 0.01 and np.cos(theta) > 0.999  # at x_G with the pole up (swing-up: theta near 2 pi k)


def test_a_wrong_local_model_is_rejected_by_the_line_search_and_reported_stalled():
    # Jacobians with the wrong sign of B: every "descent" step is uphill on the true cost. The
    # Armijo test must refuse all of them (cost never rises), mu grows, and the solve says it stalled.
    A, B, Q, R = linear_system()
    T = 20
    dyn = FunctionDynamics(lambda x, u, t: A @ x + B @ u, lambda x, u, t: (A, -B))
    cost = QuadraticCost(Q=Q, R=R, Q_f=Q, x_ref=np.zeros((T + 1, 3)), u_ref=np.zeros((T, 2)))
    res = ilqr(dyn, cost, np.array([1.0, -0.5, 0.3]), np.zeros((T, 2)), max_iterations=50, mu_max=1e6)
    assert res.reason == "stalled_no_descent" and not res.converged
    assert res.costs == [res.costs[0]] and res.cost == res.costs[0]


def test_time_limit_stops_the_solve_and_says_so():
    dyn, cost, x0 = cartpole_problem([0, 0, np.pi, 0], 40, [0, 0, 0, 0], [1000, 100, 1000, 100])
    res = ilqr(dyn, cost, x0, np.zeros((40, 1)), max_iterations=200, tol=1e-12, max_seconds=1e-9, u_min=[-10.0], u_max=[10.0])
    assert res.reason == "time_limit" and not res.converged and res.iterations == 0
    s = res.summary()
    assert s["reason"] == "time_limit" and s["cost"] == s["cost_initial"]


# --- multiple shooting (FDDP) ---------------------------------------------------------------------


def linear_problem(T=30):
    A, B, Q, R = linear_system()
    dyn = FunctionDynamics(lambda x, u, t: A @ x + B @ u, lambda x, u, t: (A, B))
    cost = QuadraticCost(Q=Q, R=R, Q_f=10 * Q, x_ref=np.zeros((T + 1, 3)), u_ref=np.zeros((T, 2)))
    return dyn, cost, np.array([1.0, -0.5, 0.3]), A, B


def test_fddp_from_infeasible_nodes_finds_the_single_shooting_optimum_and_a_feasible_trajectory():
    dyn, cost, x0, _, _ = linear_problem()
    T = cost.horizon
    single = ilqr(dyn, cost, x0, np.zeros((T, 2)), tol=1e-10)
    nodes = np.random.default_rng(0).normal(size=(T + 1, 3))  # far from any rollout: large gaps
    multi = fddp(dyn, cost, x0, np.zeros((T, 2)), nodes, tol=1e-10)
    assert multi.converged and multi.reason == "converged"
    assert multi.gaps[0] > 0.5 and multi.gaps[-1] == 0.0
    np.testing.assert_allclose(multi.U, single.U, atol=1e-8)
    np.testing.assert_allclose(multi.X, rollout(dyn, x0, multi.U), atol=1e-12)  # the nodes are a rollout: no gap left
    assert multi.cost == pytest.approx(single.cost, rel=1e-9)
    assert multi.summary()["gap_final"] == 0.0


def test_fddp_predicted_cost_change_is_exact_on_a_linear_quadratic_problem_with_gaps():
    # The model of the step alpha (gaps included) is exact when the dynamics are linear and
    # the cost quadratic, for a full step (gaps closed) and a partial one ((1 - alpha) of each gap left open).
    from leaper.control.ilqr import _errors, _forward

    dyn, cost, x0, A, B = linear_problem(12)
    T = cost.horizon
    rng = np.random.default_rng(1)
    X, U = rng.normal(size=(T + 1, 3)), 0.1 * rng.normal(size=(T, 2))
    gaps = shooting_gaps(dyn, x0, X, U)
    bp = backward_pass(np.repeat(A[None], T, 0), np.repeat(B[None], T, 0), cost, _errors(dyn, cost, X), U - cost.u_ref, 0.0,
                       gaps=gaps)
    J = cost.total(dyn, X, U)
    for alpha in (1.0, 0.5, 0.25):
        Xn, Un, gn = _forward(dyn, X, U, bp.k, bp.K, alpha, None, None, x0=x0, gaps=gaps)
        assert cost.total(dyn, Xn, Un) - J == pytest.approx(bp.expected(alpha), rel=1e-9, abs=1e-9)
        np.testing.assert_allclose(gn, (1 - alpha) * gaps, atol=1e-12)  # each gap shrinks by 1 - alpha


def test_fddp_that_ends_with_gaps_open_says_infeasible_and_not_converged():
    dyn, cost, x0, _, _ = linear_problem()
    T = cost.horizon
    nodes = np.random.default_rng(0).normal(size=(T + 1, 3))
    r = fddp(dyn, cost, x0, np.zeros((T, 2)), nodes, max_iterations=3, alphas=(0.5,))
    assert r.reason == "infeasible_max_iterations" and not r.converged
    assert r.gaps[-1] == pytest.approx(r.gaps[0] / 8)  # three half steps: 1/8 of each gap is left
