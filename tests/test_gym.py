"""Gymnasium registration: `import leaper` makes the scenes goal-conditioned gymnasium envs that pass
gymnasium's own env checker, whose rewards are `compute_reward`'s, and that reset to a plan state."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import leaper  # noqa: F401  (registers the envs)
from leaper.errors import LeaperError
from leaper.planning.plan import Plan
from tests.scene_files import write_scene


@pytest.mark.parametrize("env_id, obs_dim", [("leaper/Env1-v0", 16), ("leaper/Env2-v0", 16), ("leaper/Env3-v0", 28),
                                             ("leaper/Env3-v0 16-d", 16)])
def test_registered_envs_pass_the_env_checker(env_id, obs_dim):
    """The scene's own observation: the paper's 16-d poses, and Env 3's velocities as well (28-d, its scene's default),
    which an override turns off."""
    overrides = ["env.obs_velocities=false"] if env_id.endswith("16-d") else []
    env = gymnasium.make(env_id.split()[0], overrides=overrides)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # advice only: unbounded observations, actions in physical units
        check_env(env.unwrapped, skip_render_check=True)
    spaces = env.observation_space.spaces
    assert set(spaces) == {"observation", "achieved_goal", "desired_goal"}
    assert spaces["observation"].shape == (obs_dim,) and spaces["desired_goal"].shape == (2,)
    np.testing.assert_allclose(env.action_space.high, [0.25, 0.25, 2.5])
    env.close()


def test_rewards_are_compute_reward_and_episodes_end_at_the_horizon():
    env = gymnasium.make("leaper/Env1-v0", randomise=False)
    obs, info = env.reset(seed=3)
    env.action_space.seed(3)
    goals, desired, rewards, t = [], [], [], 0
    while True:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        t += 1
        goals.append(obs["achieved_goal"])
        desired.append(obs["desired_goal"])
        rewards.append(reward)
        assert env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info) == reward
        assert info["is_success"] == (reward == 0.0)
        if terminated or truncated:
            break
    assert truncated and not terminated and t == 50  # Env 1's 50-step episodes
    batch = env.unwrapped.compute_reward(np.array(goals), np.array(desired), [{}] * t)  # vectorised, as HER calls it
    np.testing.assert_array_equal(batch, rewards)
    on_goal = env.unwrapped.compute_reward(desired[0], desired[0], {})
    assert on_goal == 0.0 and env.unwrapped.compute_reward(desired[0] + [0.2, 0.0], desired[0], {}) == -1.0


def test_reset_starts_from_a_plan_state_or_a_given_state(tmp_path, scene1):
    from leaper.learning.scripted import scripted_push_plan

    npz, _ = scripted_push_plan(scene1).save(tmp_path)
    env = gymnasium.make("leaper/Env1-v0")
    plan = Plan.load(npz)
    obs, info = env.reset(seed=0, options={"plan": str(npz), "plan_index": 5})
    np.testing.assert_allclose(info["state"], plan.states[5])
    np.testing.assert_allclose(obs["achieved_goal"], plan.states[5, 1, :2], atol=1e-5)
    _, info = env.reset(seed=1, options={"plan": plan})  # a random valid plan state, as LeaPER's resets draw
    assert any(np.allclose(info["state"], s) for s in plan.states)
    state = scene1.x_I.copy()
    state[1, :2] = scene1.goal
    obs, info = env.reset(options={"state": state})
    assert info["is_success"]
    bad = scene1.x_I.copy()
    bad[1, 0] = -0.5
    with pytest.raises(LeaperError, match="off the table"):
        env.reset(options={"state": bad})


def test_seeded_resets_repeat_episodes_with_randomised_physics():
    env = gymnasium.make("leaper/Env2-v0")
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=7)
        actions = np.tile([0.0, 0.2, 0.0], (10, 1))
        runs.append([env.step(a)[0]["observation"] for a in actions])
        physics = env.unwrapped.sim.physics[0]
    np.testing.assert_array_equal(runs[0], runs[1])
    assert physics["mass"] != [0.3, 0.3, 0.3]  # randomised, as in training


def test_a_users_scene_file_is_a_gymnasium_env(tmp_path):
    from leaper.envs.gym import make_env

    path = write_scene(tmp_path / "mine")
    env = make_env(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)
    assert env.unwrapped.scene.name == "corner" and env.unwrapped.scene.horizon == 40
    env2 = gymnasium.make("leaper/Scene-v0", scene=str(path), overrides=["env.horizon=30"])
    assert env2.unwrapped.scene.horizon == 30
    obs, _ = env2.reset(seed=0)
    np.testing.assert_allclose(obs["desired_goal"], [0.3, 0.52])
