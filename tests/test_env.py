"""The MuJoCo rearrangement env: physics that pushes, the observation/goal/reward contract,
resets to C-states, seeded domain randomisation, and faults that are flagged, not hidden."""

import numpy as np
import pytest

from leaper.envs.rearrangement import RearrangementEnv, observation
from leaper.errors import InvalidStateError
from leaper.scene import CUBE2, HAND, TARGET


def push(env, steps, action):
    out = None
    for _ in range(steps):
        out = env.step(np.tile(action, (env.num_envs, 1)))
    return out


def test_reset_to_a_c_state_is_exact_and_at_rest(scene1):
    env = RearrangementEnv(scene1, num_envs=2, seed=0, randomise=False)
    states = scene1.sample_start(np.random.default_rng(1), 2)
    obs = env.reset(states=states)
    np.testing.assert_allclose(env.get_states(), states, atol=1e-9)
    np.testing.assert_allclose(obs["observation"], observation(states), atol=1e-6)
    assert all(np.all(d.qvel == 0) for d in env.datas)
    np.testing.assert_allclose(obs["achieved_goal"], states[:, TARGET, :2], atol=1e-6)
    np.testing.assert_allclose(obs["desired_goal"], np.tile(scene1.goal, (2, 1)), atol=1e-6)
    assert obs["observation"].shape == (2, 16) and obs["observation"].dtype == np.float32


def test_partial_reset_touches_only_masked_envs(scene1):
    env = RearrangementEnv(scene1, num_envs=3, seed=0, randomise=False)
    env.reset()
    push(env, 3, [0.0, 0.25, 0.0])
    before = env.get_states()
    env.reset(states=scene1.x_I[None], mask=np.array([False, True, False]))
    after = env.get_states()
    np.testing.assert_allclose(after[[0, 2]], before[[0, 2]])
    np.testing.assert_allclose(after[1], scene1.x_I, atol=1e-9)
    assert list(env.t) == [3, 0, 3]


def test_hand_pushes_target_and_objects_stop_when_released(scene1):
    env = RearrangementEnv(scene1, num_envs=1, seed=0, randomise=False)
    env.reset(states=scene1.x_I[None])
    push(env, 12, [0.0, 0.25, 0.0])  # 1.2 s at 0.25 m/s: contact after ~0.3 s, then pushing
    s = env.get_states()[0]
    assert s[HAND, 1] == pytest.approx(scene1.x_I[HAND, 1] + 0.3, abs=0.02)  # the velocity servo tracks
    assert s[TARGET, 1] > scene1.x_I[TARGET, 1] + 0.15  # the target was pushed forward
    push(env, 3, [0.0, 0.0, 0.0])
    s1 = env.get_states()[0]
    push(env, 5, [0.0, 0.0, 0.0])
    s2 = env.get_states()[0]
    assert np.abs(s2 - s1).max() < 2e-3  # friction brings everything to rest


def test_reward_and_success_follow_the_goal_disc(scene1):
    env = RearrangementEnv(scene1, num_envs=2, seed=0, randomise=False)
    inside = scene1.x_I.copy()
    inside[TARGET, :2] = scene1.goal + [0.03, 0.0]
    inside[HAND, :2] = [0.2, 0.1]
    env.reset(states=np.stack([inside, scene1.x_I]))
    step = push(env, 1, [0.0, 0.0, 0.0])
    assert list(step.reward) == [0.0, -1.0]
    assert list(step.success) == [True, False]
    ag = np.array([[0.5, 0.6], [0.5, 0.66], [0.5, 0.64]])
    np.testing.assert_array_equal(env.compute_reward(ag, np.tile(scene1.goal, (3, 1))), [0.0, -1.0, 0.0])


def test_episode_ends_at_the_horizon(scene1):
    env = RearrangementEnv(scene1, num_envs=1, seed=0, randomise=False)
    env.reset()
    for t in range(scene1.horizon):
        step = env.step(np.zeros((1, 3)))
        assert bool(step.done[0]) == (t == scene1.horizon - 1)


def test_actions_are_clipped_to_the_limits(scene1):
    env = RearrangementEnv(scene1, num_envs=1, seed=0, randomise=False)
    state = scene1.x_I.copy()
    state[HAND, :2] = [0.15, 0.6]  # free space, nothing to push
    env.reset(states=state[None])
    push(env, 4, [5.0, 0.0, 0.0])
    assert env.get_states()[0, HAND, 0] - 0.15 == pytest.approx(0.1, abs=0.01)  # 0.25 m/s, not 5


def test_reset_refuses_states_in_the_wall(scene2):
    env = RearrangementEnv(scene2, num_envs=1, seed=0)
    bad = scene2.x_I.copy()
    bad[CUBE2, :2] = scene2.walls[0, :2]
    with pytest.raises(InvalidStateError, match="cube2 overlaps a wall"):
        env.reset(states=bad[None])


def test_domain_randomisation_is_seeded_valid_and_switchable(scene1):
    a = RearrangementEnv(scene1, num_envs=4, seed=7)
    b = RearrangementEnv(scene1, num_envs=4, seed=7)
    a.reset(), b.reset()
    assert a.physics == b.physics
    masses = np.array([p["mass"] for p in a.physics])
    frictions = np.array([p["friction"] for p in a.physics])
    assert masses.min() >= 0.05 * 0.3 and frictions.min() >= 0.05 * 0.5  # invalid draws were redrawn
    assert masses.std() > 0.05 and frictions.std() > 0.05
    np.testing.assert_allclose(a.models[0].body_mass[a.randomiser.cube_bodies], masses[0])
    nominal = RearrangementEnv(scene1, num_envs=2, seed=7, randomise=False)
    nominal.reset()
    assert all(p["mass"] == [0.3, 0.3, 0.3] for p in nominal.physics)


def test_a_wide_physics_draw_still_simulates(scene1):
    """Heavy, slippery and sticky draws from the randomisation all give finite, sane motion."""
    env = RearrangementEnv(scene1, num_envs=8, seed=11)
    env.reset(states=np.repeat(scene1.x_I[None], 8, 0))
    step = push(env, 15, [0.0, 0.25, 0.0])
    assert not step.fault.any()
    s = env.get_states()
    assert np.all(np.isfinite(s)) and np.all(s[:, TARGET, 1] > scene1.x_I[TARGET, 1] + 0.05)


def test_simulation_faults_end_the_episode_flagged(scene1):
    env = RearrangementEnv(scene1, num_envs=2, seed=0, randomise=False)
    env.reset()
    env.datas[0].qvel[:] = np.nan  # MuJoCo warns (bad qvel) and silently resets this world
    step = env.step(np.zeros((2, 3)))
    assert list(step.fault) == [True, False]
    assert list(step.done) == [True, False]
    assert not step.success[0]
    assert env.fault_count == 1
    env.step(np.zeros((2, 3)))
    assert env.fault_count == 1  # counted once per episode
    env.reset(mask=np.array([True, False]))
    assert not env.faulted.any()


def test_observation_noise_only_on_observations(scene1):
    env = RearrangementEnv(scene1, num_envs=1, seed=0, randomise=False, obs_noise=True)
    obs = env.reset(states=scene1.x_I[None])
    clean = observation(scene1.x_I[None])
    diff = np.abs(obs["observation"] - clean)
    assert 0 < diff[0, [0, 1]].max() <= 0.01 + 1e-6
    np.testing.assert_allclose(obs["achieved_goal"][0], scene1.x_I[TARGET, :2], atol=1e-6)


def test_observed_velocities_are_the_bodies_se2_velocities(scene1):
    """env.obs_velocities (beyond the paper): the paper's 16 numbers first, unchanged, then (vx, vy, wz) per body."""
    poses = RearrangementEnv(scene1, num_envs=1, seed=0, randomise=False)
    env = RearrangementEnv(scene1, num_envs=1, seed=0, randomise=False, obs_velocities=True)
    assert (poses.obs_dim, env.obs_dim) == (16, 28)
    obs, obs16 = env.reset(states=scene1.x_I[None]), poses.reset(states=scene1.x_I[None])
    assert obs["observation"].shape == (1, 28) and np.all(obs["observation"][0, 16:] == 0)  # a reset is at rest
    before = env.get_states()[0]
    step, step16 = push(env, 8, [0.0, 0.25, 0.0]), push(poses, 8, [0.0, 0.25, 0.0])  # contact after ~0.3 s: pushing
    np.testing.assert_array_equal(step.obs[:, :16], step16.obs)
    v = step.obs[0, 16:].reshape(4, 3)
    assert v[HAND, 1] == pytest.approx(0.25, abs=0.02) and abs(v[HAND, 0]) < 0.02  # the velocity servo tracks
    assert v[TARGET, 1] > 0.1 and abs(v[CUBE2]).max() < 1e-3  # the pushed target moves, an untouched cube does not
    prev = env.get_states()[0]
    now = push(env, 1, [0.0, 0.25, 0.0])
    moved = (env.get_states()[0] - prev)[TARGET, :2] / scene1.control_dt  # over the next step: close to what was seen
    assert now.obs[0, 16:].reshape(4, 3)[TARGET, 1] == pytest.approx(moved[1], rel=0.3)
    assert env.get_states()[0][TARGET, 1] > before[TARGET, 1]
    rest = push(env, 8, [0.0, 0.0, 0.0])
    assert np.abs(rest.obs[0, 16:]).max() < 0.01  # released: friction stops every body, and the observation says so


def test_threaded_stepping_equals_serial(scene1):
    states = scene1.sample_start(np.random.default_rng(0), 4)
    runs = []
    for threads in (1, 2):
        env = RearrangementEnv(scene1, num_envs=4, seed=3, threads=threads)
        env.reset(states=states)
        push(env, 5, [0.05, 0.25, 0.5])
        runs.append(env.get_states())
        env.close()
    np.testing.assert_array_equal(runs[0], runs[1])
