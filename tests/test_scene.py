"""The Scene: one spec for both engines; validity of C-states; the start distribution S."""

import re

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


def test_a_new_scene_is_only_a_new_yaml_file(tmp_path, scene1):
    """A scene file in the user's own folder, no code and no package file touched."""
    from leaper.config import scene_config
    from leaper.scene import Scene
    from tests.scene_files import write_scene

    path = write_scene(tmp_path / "mine")
    for where in (path, str(path)):
        s = Scene.from_config(scene_config(where))
        assert s.name == "corner" and s.horizon == 40 and s.table == (0.0, 0.9, 0.0, 0.7)
        np.testing.assert_allclose(s.goal, [0.3, 0.52])
        np.testing.assert_allclose(s.walls, [[0.6, 0.4, 0.2, 0.06, 0.0]])
        assert s.hash != scene1.hash
    loose = tmp_path / "loose.yaml"  # a file not in an env/ folder is composed from a copy
    loose.write_text(path.read_text())
    assert Scene.from_config(scene_config(loose)).hash == Scene.from_config(scene_config(path)).hash
    assert scene_config("env1", ["env.horizon=60"]).horizon == 60  # shipped scenes by name


def test_invalid_start_configuration_is_refused():
    import dataclasses

    from leaper.errors import ConfigError
    from leaper.scene import Scene

    # composing the config already refuses it (before any run folder), naming the fix
    with pytest.raises(ConfigError, match="x_I of scene env2 is invalid: target overlaps a wall; fix the poses"):
        load_env_config("env2", ["env.cubes.target=[0.5,0.42,0.0]"])
    cfg = load_env_config("env2")
    bad = dataclasses.replace(cfg, cubes=dataclasses.replace(cfg.cubes, target=[0.5, 0.42, 0.0]))
    with pytest.raises(InvalidStateError, match="x_I"):
        Scene.from_config(bad)


@pytest.mark.parametrize("goal, problem", [("[0.5,0.9]", "off the table"), ("[-0.1,0.5]", "off the table"),
                                           ("[0.5,0.42]", "inside env.walls[0]")])
def test_an_unreachable_goal_is_refused_when_the_config_is_composed(goal, problem):
    from leaper.errors import ConfigError

    with pytest.raises(ConfigError, match=re.escape(problem)) as e:
        load_env_config("env2", [f"env.goal.position={goal}"])
    assert "\n" not in str(e.value)


def test_scene_hash_covers_geometry_and_task_not_physics_or_noise(scene1, scene2):
    """Plans and checkpoints are refused for another layout; robustness tests (physics, noise) are not another scene."""
    assert len({scene1.hash, scene2.hash, load_scene("env3").hash}) == 3
    assert load_scene("env1").hash == scene1.hash  # stable across compositions
    for same in (["env.randomisation.enabled=false"], ["env.start_noise.position=0.05"], ["env.cubes.mass=0.5"],
                 ["env.physics.threads=1"], ["env.horizon=80"], ["env.obs_noise.enabled=true"]):
        assert load_scene("env1", same).hash == scene1.hash, same
    for other in (["env.goal.position=[0.5,0.58]"], ["env.cubes.target=[0.5,0.21,0.0]"], ["env.table.x_max=1.1"],
                  ["env.walls=[[0.8,0.7,0.1,0.05,0.0]]"], ["env.cubes.size=0.07"]):
        assert load_scene("env1", other).hash != scene1.hash, other
