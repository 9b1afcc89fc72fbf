"""CartPole: the GoalEnv interface, physics, reward/goal, the S/U/O sources and pi* from the shared iLQR."""

import numpy as np
import pytest

from leaper.ablation.config import OptimalPolicyConfig
from leaper.ablation.distributions import visitation_sample
from leaper.ablation.optimal import CartPoleILQRDynamics, optimal_actions, optimal_state_distribution
from leaper.envs.cartpole import CartPoleEnv
from leaper.errors import ConfigError, LeaperError


@pytest.fixture(scope="module")
def cfg():
    from leaper.compose import compose_typed
    from leaper.config import AblateCommand

    return compose_typed("ablate", AblateCommand, []).env  # the shipped conf/env/cartpole.yaml


@pytest.fixture(scope="module")
def optimal(cfg):
    env = CartPoleEnv(cfg)
    return env, *optimal_state_distribution(env, OptimalPolicyConfig(rollouts=200), np.random.default_rng(0))


def energy(s, c):
    """Total mechanical energy of the cart-pole (pole as a uniform rod of half-length l)."""
    x_dot, th, w = s[..., 1], s[..., 2], s[..., 3]
    mc, mp, l = c.cart_mass, c.pole_mass, c.pole_half_length
    v_com2 = (x_dot + l * w * np.cos(th)) ** 2 + (l * w * np.sin(th)) ** 2
    return 0.5 * mc * x_dot**2 + 0.5 * mp * v_com2 + 0.5 * mp * (l**2 / 3) * w**2 + mp * c.gravity * l * np.cos(th)


def test_goal_env_interface_shapes_and_partial_reset(cfg):
    env = CartPoleEnv(cfg, num_envs=3, seed=1)
    obs = env.reset()
    assert obs["observation"].shape == (3, env.obs_dim) and obs["observation"].dtype == np.float32
    assert obs["achieved_goal"].shape == obs["desired_goal"].shape == (3, env.goal_dim)
    np.testing.assert_allclose(obs["desired_goal"], [[cfg.goal_x, 0.0]] * 3)
    for _ in range(5):
        step = env.step(np.ones((3, 1)))
    assert env.t.tolist() == [5, 5, 5]
    s = np.array([[0.3, 0.0, 0.1, 0.0]])
    env.reset(s, mask=np.array([False, True, False]))
    assert env.t.tolist() == [5, 0, 5]
    np.testing.assert_allclose(env.get_states()[1], s[0])
    assert not step.done.any()
    for _ in range(cfg.horizon - 5):
        step = env.step(np.zeros((3, 1)))
    assert step.done.tolist() == [True, False, True]  # fixed horizon per env, no early termination


def test_physics_conserves_energy_without_force_and_forces_push_the_cart(cfg):
    env = CartPoleEnv(cfg, num_envs=2)
    s = s0 = np.array([[0.0, 0.0, 0.4, 0.0], [0.0, 0.5, -1.0, 2.0]])
    e0 = energy(s0, cfg)
    for _ in range(100):  # 5 s of free swinging: RK4 keeps the frictionless system's energy
        s = env.dynamics(s, np.zeros((2, 1)))  # the dynamics alone (the env freezes a fallen pole)
    np.testing.assert_allclose(energy(s, cfg), e0, rtol=1e-3)
    # A push to +x accelerates the cart to +x and tips the pole back.
    env.reset(np.zeros((2, 4)))
    env.step(np.array([[cfg.force_max], [100.0]]))  # over the limit: clipped to force_max
    np.testing.assert_allclose(env.get_states()[0], env.get_states()[1])
    assert env.get_states()[0, 1] > 0 and env.get_states()[0, 3] < 0  # cart right, pole tips back (left)


def test_reward_is_zero_only_at_x_goal_with_the_pole_up(cfg):
    env = CartPoleEnv(cfg)
    g = np.array([cfg.goal_x, 0.0])
    tx, tt = cfg.goal_tolerance_x, cfg.goal_tolerance_theta
    ag = np.array([[cfg.goal_x, 0.0], [cfg.goal_x + 0.9 * tx, -0.9 * tt], [cfg.goal_x + 1.1 * tx, 0.0],
                   [cfg.goal_x, 1.1 * tt], [cfg.goal_x, np.pi], [0.0, 0.0]])
    assert env.compute_reward(ag, np.broadcast_to(g, ag.shape)).tolist() == [0, 0, -1, -1, -1, -1]
    # A goal's angle is not compared: the pole must be up even for a goal HER relabelled with a falling pole's angle.
    assert env.compute_reward(np.array([0.3, 0.9 * tt]), np.array([0.3, 1.0])) == 0
    assert env.compute_reward(np.array([0.3, 1.0]), np.array([0.3, 1.0])) == -1
    assert env.compute_reward(np.array([0.3, np.pi - 0.05]), np.array([0.3, -np.pi + 0.05])) == -1
    # Step reward and success agree with compute_reward; a fallen pole at x_G is not success.
    env = CartPoleEnv(cfg, num_envs=2)
    env.reset(np.array([[cfg.goal_x, 0.0, 0.0, 0.0], [cfg.goal_x, 0.0, np.pi, 0.0]]))
    step = env.step(np.zeros((2, 1)))
    assert step.reward.tolist() == [0, -1] and step.success.tolist() == [True, False]


def test_leaving_the_bounds_is_an_absorbing_failure(cfg):
    """The cart off the track or the pole fallen (x or theta outside the bounds) freezes the state until the
    fixed horizon ends; every remaining step scores -1, and the episode is no success."""
    env = CartPoleEnv(cfg, num_envs=3)
    lo, hi = np.asarray(cfg.bounds_low), np.asarray(cfg.bounds_high)
    starts = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.9 * hi[2], 0.0], [0.95 * hi[0], 2.0, 0.0, 0.0]])
    env.reset(starts)
    assert not env.failed.any()
    for _ in range(3):
        step = env.step(np.zeros((3, 1)))
    assert env.failed.tolist() == [False, True, True]  # pole fell past the theta bound; cart ran off the track
    frozen = env.get_states()
    assert env.out_of_bounds(frozen).tolist() == [False, True, True]
    for _ in range(cfg.horizon - 3):
        step = env.step(np.full((3, 1), cfg.force_max))
        np.testing.assert_array_equal(env.get_states()[1:], frozen[1:])  # absorbing: no force moves it again
        assert step.reward[1:].tolist() == [-1, -1] and not step.success[1:].any()
    assert step.done.all()  # the horizon still ends every episode at once
    # A reset clears the failure (a reset state outside the bounds is failed at once).
    env.reset(np.array([[cfg.goal_x, 0, 0, 0], [0, 0, 0, 0], [0, 0, 1.5 * hi[2], 0]]))
    assert env.failed.tolist() == [False, False, True]
    # pi*'s rollouts, made without the env, are judged by the same rule.
    traj = np.zeros((2, cfg.horizon + 1, 4))
    traj[:, -1, 0] = cfg.goal_x
    traj[1, 5, 2] = 1.1 * hi[2]  # fell on the way, though back up at x_G at the end
    assert env.successful(traj).tolist() == [True, False]


def test_start_and_uniform_distributions_have_their_supports(cfg):
    env = CartPoleEnv(cfg)
    rng = np.random.default_rng(0)
    s = env.sample_start(rng, 5000)
    noise = np.asarray(cfg.start_noise)
    assert np.all(np.abs(s) <= noise) and np.all(s.max(0) > 0.95 * noise)
    u = env.sample_uniform(rng, 5000)
    lo, hi = np.asarray(cfg.bounds_low), np.asarray(cfg.bounds_high)
    assert np.all(u >= lo) and np.all(u <= hi)
    # Uniform: each coordinate's mean and std match U(lo, hi).
    np.testing.assert_allclose(u.mean(0), (lo + hi) / 2, atol=0.05 * (hi - lo).max())
    np.testing.assert_allclose(u.std(0), (hi - lo) / np.sqrt(12), rtol=0.05)


def test_complex_step_jacobians_match_central_differences(cfg):
    dyn = CartPoleILQRDynamics(CartPoleEnv(cfg).dynamics)
    x, u = np.array([0.2, -0.3, 0.5, 1.0]), np.array([4.0])
    A, B = dyn.linearize(x, u, 0)
    eps = 1e-6
    A_fd = np.stack([(dyn.step(x + eps * e, u, 0) - dyn.step(x - eps * e, u, 0)) / (2 * eps) for e in np.eye(4)], axis=1)
    B_fd = ((dyn.step(x, u + eps, 0) - dyn.step(x, u - eps, 0)) / (2 * eps))[:, None]
    np.testing.assert_allclose(A, A_fd, atol=1e-8)
    np.testing.assert_allclose(B, B_fd, atol=1e-8)


def test_ilqr_optimal_policy_from_S_reaches_x_goal_with_the_pole_up(cfg, optimal):
    env, O, result = optimal
    assert result.converged
    assert env.in_goal(result.X[-1]) and abs(result.X[-1, 1]) < 0.05  # the nominal ends at x_G, pole up, at rest
    assert np.all(np.abs(result.U) <= cfg.force_max + 1e-9)
    # Closed loop from every S draw: at the goal at the last step, and the pole never fell on the way.
    assert O.success_rate == 1.0
    assert np.all(np.abs(O.trajectories[:, :, 2]) < np.pi / 2)
    # The vectorised pi* is exactly the shared iLQR's controller.
    s = env.sample_start(np.random.default_rng(3), 4)
    for t in (0, 10, len(result.U) - 1, len(result.U) + 5):
        batch = optimal_actions(result, t, s)
        np.testing.assert_allclose(batch, np.stack([result.control(t, si) for si in s]), atol=1e-12)


def test_optimal_states_support_and_visitation_sampling(cfg, optimal):
    env, O, result = optimal
    assert O.trajectories.shape == (200, cfg.horizon + 1, 4)
    # Every draw from O is a state some pi* rollout visited; O covers the way from x_I to x_G.
    draws = O.sample(np.random.default_rng(0), 300)
    states = O.states
    assert all(np.any(np.all(states == d, axis=1)) for d in draws)
    assert states[:, 0].min() < 0.05 and states[:, 0].max() > cfg.goal_x - cfg.goal_tolerance_x
    # visitation_sample: one uniformly random step of a rollout, so every step index is equally likely.
    traj = np.broadcast_to(np.arange(cfg.horizon + 1, dtype=float)[None, :, None], (4000, cfg.horizon + 1, 1))
    t = visitation_sample(traj, np.random.default_rng(1))[:, 0]
    assert abs(t.mean() - cfg.horizon / 2) < 1.0 and t.min() == 0 and t.max() == cfg.horizon


def test_pi_star_that_cannot_reach_the_goal_is_refused(cfg):
    import dataclasses

    weak = dataclasses.replace(cfg, force_max=0.5)  # too weak to move 1 m in 3 s with the pole up
    with pytest.raises(LeaperError, match="pi\\* reaches the goal in only"):
        optimal_state_distribution(CartPoleEnv(weak), OptimalPolicyConfig(rollouts=20, iterations=3), np.random.default_rng(0))


def test_bad_cartpole_config_is_one_line_error(cfg):
    import dataclasses

    with pytest.raises(ConfigError, match="goal_x"):
        dataclasses.replace(cfg, goal_x=5.0).validate()
    with pytest.raises(ConfigError, match="bounds_low"):
        dataclasses.replace(cfg, bounds_low=[0, 0, 0, 0], bounds_high=[0, 1, 1, 1]).validate()
    with pytest.raises(ConfigError, match="goal region must lie inside"):
        dataclasses.replace(cfg, goal_tolerance_theta=1.0).validate()  # a pole up to 1 rad would be failure and goal at once
