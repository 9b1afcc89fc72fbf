"""Environment and planner fidelity: the friction MuJoCo really uses, workspace bounds, clearance."""

import mujoco
import numpy as np
import pytest

from leaper.envs.mjcf import pair_friction
from leaper.envs.rearrangement import RearrangementEnv
from leaper.planning.physics import PushingModel
from leaper.scene import HAND, TARGET


def _target_on_wall(scene):
    s = scene.x_I.copy()
    wall = scene.walls[0]
    s[TARGET] = [0.6, wall[1] - wall[3] / 2 - scene.cube_size / 2 + 5e-4, 0.0]
    s[HAND] = [0.6, 0.15, 0.0]
    return s


def test_wall_target_contact_uses_the_geometric_mean_of_the_sampled_frictions(scene3):
    """Read back the friction of MuJoCo's own wall-target contact, episode after episode."""
    env = RearrangementEnv(scene3, num_envs=1, seed=3, randomise=True, threads=1)
    m, state = env.models[0], _target_on_wall(scene3)
    wall, target = m.geom("wall0").id, m.geom("target").id
    seen = []
    for _ in range(20):
        env.reset(states=state[None])
        d = env.datas[0]
        mujoco.mj_step(m, d, nstep=5)
        mu = [d.contact[i].friction[0] for i in range(d.ncon) if {d.contact[i].geom1, d.contact[i].geom2} == {wall, target}]
        assert mu, "the target resting on the wall must touch it"
        expected = float(pair_friction(m.geom_friction[wall, 0], m.geom_friction[target, 0]))
        assert mu[0] == pytest.approx(expected, rel=1e-9)
        assert mu[0] < max(m.geom_friction[wall, 0], m.geom_friction[target, 0]) or m.geom_friction[wall, 0] == m.geom_friction[target, 0]
        seen.append(mu[0])
    assert len(set(np.round(seen, 6))) > 10  # redrawn every episode


def test_nominal_pairs_have_the_nominal_friction(scene3):
    """Both tangential directions, in the compiled model itself (iLQR's dynamics use it) and in the env."""
    from leaper.envs.mjcf import build_model

    env = RearrangementEnv(scene3, num_envs=1, seed=0, randomise=False, threads=1)
    for model in (build_model(scene3), env.models[0]):
        np.testing.assert_allclose(model.pair_friction[:, :2], 0.5)
        np.testing.assert_allclose(model.pair_friction[:, 2:], [[0.005, 0.0001, 0.0001]] * model.npair)


def test_hand_and_cubes_stay_on_the_table(scene1):
    """Full-speed pushes towards every edge: the hand stops at its joint limits, cubes at the rim."""
    env = RearrangementEnv(scene1, num_envs=4, seed=0, randomise=False, threads=1)
    x0, x1, y0, y1 = scene1.table
    env.reset(states=np.repeat(scene1.x_I[None], 4, axis=0))
    lim = scene1.action_limits
    actions = np.array([[-lim[0], 0, 0], [lim[0], 0, 0], [0, -lim[1], 0], [0, lim[1], 0]])
    for _ in range(60):  # 6 s at 0.25 m/s: 1.5 m, more than the table
        env.step(actions)
        s = env.get_states()
        assert np.all(s[:, :, 0] >= x0 - 0.01) and np.all(s[:, :, 0] <= x1 + 0.01)
        assert np.all(s[:, :, 1] >= y0 - 0.01) and np.all(s[:, :, 1] <= y1 + 0.01)
    assert s[3, TARGET, 1] > y1 - 0.03  # pushed to the far edge and held there by the rim
    assert s[1, HAND, 0] == pytest.approx(x1, abs=0.01)


def test_clearance_refuses_a_cube_near_a_wall_but_not_the_hand(scene3):
    state = _target_on_wall(scene3)
    state[TARGET, 1] -= 0.01  # 1 cm from the wall
    flat = list(state.reshape(-1))
    assert PushingModel(scene3, "quasistatic", 10, clearance=0.0).problem(flat) is None
    assert "clearance" in PushingModel(scene3, "quasistatic", 10, clearance=0.02).problem(flat)
    state[TARGET, 1] -= 0.02  # 3 cm away
    assert PushingModel(scene3, "quasistatic", 10, clearance=0.02).problem(list(state.reshape(-1))) is None
    hand_near = scene3.x_I.copy()
    hand_near[HAND, 1] = scene3.walls[0][1] - scene3.walls[0][3] / 2 - 0.05 - 0.001  # fingertips 1 mm off the wall
    assert PushingModel(scene3, "quasistatic", 10, clearance=0.02).problem(list(hand_near.reshape(-1))) is None


def test_planner_rim_keeps_cubes_clear_of_the_rim_mujoco_builds(scene1):
    from leaper.envs.mjcf import build_model

    model = build_model(scene1)
    x0, x1, y0, y1 = scene1.table
    inner = []  # MuJoCo's rim: the inner faces of its four boxes
    for name, side in (("rim_xmin", +1), ("rim_xmax", -1), ("rim_ymin", +1), ("rim_ymax", -1)):
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
        axis = 0 if name[4] == "x" else 1
        inner.append(model.geom_pos[g][axis] + side * model.geom_size[g][axis])
    clearance = 0.02
    planner = PushingModel(scene1, "quasistatic", 10, clearance=clearance, rim=True)
    np.testing.assert_allclose(planner._rim_inner, np.array(inner) + clearance * np.array([1, -1, 1, -1]), atol=1e-9)

    def at_far_edge(gap, yaw=0.0):  # the target's nearest point `gap` metres from the far rim's inner face
        state = scene1.x_I.copy()
        reach = (abs(np.cos(yaw)) + abs(np.sin(yaw))) * scene1.cube_size / 2
        state[TARGET] = [0.5, inner[3] - gap - reach, yaw]
        return list(state.reshape(-1))

    without = PushingModel(scene1, "quasistatic", 10, clearance=clearance)
    assert without.problem(at_far_edge(0.001)) is None  # centres on the table: all the earlier plans asked
    assert "rim" in planner.problem(at_far_edge(0.015)) and "rim" in planner.problem(at_far_edge(0.015, yaw=np.pi / 4))
    assert planner.problem(at_far_edge(0.025)) is None and planner.problem(at_far_edge(0.025, yaw=np.pi / 4)) is None
    hand_at_edge = scene1.x_I.copy()
    hand_at_edge[HAND, 1] = y0  # the hand is bounded by its joints, not the rim
    assert planner.problem(list(hand_at_edge.reshape(-1))) is None


def test_a_rim_plan_replays_and_keeps_every_cube_clear_of_the_rim(scene1):
    from dataclasses import replace

    from leaper.planning import PlannerConfig, plan_scene, replay

    cfg = replace(PlannerConfig(contact="weld", time_limit=120.0), rim=True)
    plan, _ = plan_scene(scene1, cfg, 0)
    assert plan.meta["planner"]["rim"] is True
    replayed = replay(scene1, plan)  # with the rim test the plan was made with
    assert np.max(np.abs(replayed - plan.states)[..., :2]) <= 1e-3 and scene1.in_goal(replayed[-1])
    model = PushingModel.of(scene1, cfg)
    assert all(model.problem(list(s.reshape(-1))) is None for s in plan.states)


def test_each_friction_draw_is_named_by_the_entity_it_was_written_to(scene3):
    """eval.json's physics["friction"][i] is the draw of randomiser.friction_names[i]: read it back from the model."""
    env = RearrangementEnv(scene3, num_envs=1, seed=5, randomise=True, threads=1)
    env.reset(states=scene3.x_I[None])
    names, drawn, m = env.randomiser.friction_names, env.physics[0]["friction"], env.models[0]
    assert names == ["table", "rim", "wall0", "hand", "target", "cube2", "cube3"]
    geom = {"rim": "rim_xmin", "hand": "hand0"}
    for name, value in zip(names, drawn, strict=True):
        assert m.geom_friction[m.geom(geom.get(name, name)).id, 0] == pytest.approx(value)
    env.close()
