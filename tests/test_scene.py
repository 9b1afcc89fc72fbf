"""The Scene: one spec for both engines; validity of C-states; the start distribution S."""

import numpy as np
import pytest

from leaper.errors import InvalidStateError
from leaper.scene import HAND, TARGET, penetration, box_corners, transform
from tests.conftest import load_env_config, load_scene


def test_paper_dimensions(scene1, scene2, scene3):
    for s in (scene1, scene2, scene3):
        assert s.cube_size == pytest.approx(0.08)
        assert s.goal_radius == pytest.approx(0.05)
        assert s.control_dt == pytest.approx(0.1)
        np.testing.assert_allclose(s.action_limits, [0.25, 0.25, 2.5])
    assert (scene1.horizon, scene2.horizon, scene3.horizon) == (50, 50, 150)
    assert len(scene1.walls) == 0
    np.testing.assert_allclose(scene2.walls[0, 2:4], [0.30, 0.08])
    np.testing.assert_allclose(scene3.walls[0, 2:4], [0.70, 0.08])


def test_target_starts_in_front_and_goal_is_at_the_back(scene1, scene2, scene3):
    for s in (scene1, scene2, scene3):
        assert s.x_I[TARGET, 1] < s.goal[1] - 0.3
        assert s.x_I[HAND, 1] < s.x_I[TARGET, 1]
        assert not s.in_goal(s.x_I)


@pytest.mark.parametrize("name", ["env2", "env3"])
def test_wall_blocks_the_straight_path(name):
    s = load_scene(name)
    wall = s.walls[0]
    assert wall[0] - wall[2] / 2 < s.goal[0] < wall[0] + wall[2] / 2
    assert s.x_I[TARGET, 1] < wall[1] < s.goal[1]


def test_penetration_of_boxes():
    a = box_corners(0, 0, 0.08, 0.08)
    assert penetration(a, transform(a, (0.07, 0, 0))) == pytest.approx(0.01)
    assert penetration(a, transform(a, (0.10, 0, 0))) < 0
    rotated = transform(a, (0.0, 0.0, np.pi / 4))
    assert penetration(a, rotated) > 0.04


def test_invalid_states_are_refused_with_a_reason(scene2):
    s = scene2.x_I.copy()
    s[TARGET, :2] = scene2.walls[0, :2]
    assert "wall" in scene2.state_problem(s)
    with pytest.raises(InvalidStateError, match="wall"):
        scene2.check_state(s)
    s = scene2.x_I.copy()
    s[TARGET, 0] = -0.1
    assert "off the table" in scene2.state_problem(s)
    s = scene2.x_I.copy()
    s[2, :2] = s[TARGET, :2] + [0.03, 0.0]
    assert "overlaps" in scene2.state_problem(s)
    assert scene2.state_problem(scene2.x_I) is None


def test_start_distribution_is_seeded_bounded_and_valid(scene3):
    a = scene3.sample_start(np.random.default_rng(3), 20)
    b = scene3.sample_start(np.random.default_rng(3), 20)
    np.testing.assert_array_equal(a, b)
    dev = np.abs(a - scene3.x_I)
    assert dev[..., :2].max() <= 0.02 + 1e-12 and dev[..., 2].max() <= 0.2 + 1e-12
    assert dev.std() > 0.005  # it is noisy, not x_I twenty times
    assert all(scene3.state_problem(s) is None for s in a)


def test_a_new_scene_is_only_a_new_config():
    cfg = load_env_config("env1", ["env.goal.position=[0.3,0.7]", "env.name=mine"])
    from leaper.scene import Scene

    s = Scene.from_config(cfg)
    assert s.name == "mine"
    np.testing.assert_allclose(s.goal, [0.3, 0.7])


def test_invalid_start_configuration_is_refused():
    from leaper.scene import Scene

    cfg = load_env_config("env2", ["env.cubes.target=[0.5,0.42,0.0]"])
    with pytest.raises(InvalidStateError, match="x_I"):
        Scene.from_config(cfg)
