"""PC-RRT plans, checked not assumed: replay from x_I, validity, goal, determinism, the plan cache."""

import json
from dataclasses import replace

import numpy as np
import pytest

from leaper.errors import PlanningFailed
from leaper.planning import PlannerConfig, get_plan, plan_scene, replay
from leaper.planning.cache import cache_folder
from leaper.planning.pcrrt import attempt_seeds
from tests.conftest import load_scene

# (env, contact, algorithm, seed): seeds whose search takes ~0.1-1 CPU-s here. RRT is the
# paper's planner; Env 3 quasi-static uses KPIECE1, the fastest configuration measured
# (benchmarks/planning_time.py: RRT needs ~7 CPU-s there). A search is deterministic for its
# seed, so the generous time limit only guards against a loaded machine.
CASES = [
    ("env1", "quasistatic", "rrt", 0),
    ("env1", "weld", "rrt", 0),
    ("env2", "quasistatic", "rrt", 1),
    ("env2", "weld", "rrt", 0),
    ("env3", "quasistatic", "kpiece", 7),
    ("env3", "weld", "rrt", 0),
]
LIMIT = 120.0


@pytest.fixture(scope="module")
def scenes():
    return {name: load_scene(name) for name in ("env1", "env2", "env3")}


@pytest.mark.parametrize("env, contact, algorithm, seed", CASES)
def test_plan_replays_within_1mm_and_ends_in_the_goal(scenes, env, contact, algorithm, seed):
    scene = scenes[env]
    cfg = PlannerConfig(contact=contact, algorithm=algorithm, time_limit=LIMIT)
    plan, stats = plan_scene(scene, cfg, seed)
    assert stats.solved and stats.propagations > 0
    np.testing.assert_array_equal(plan.states[0], scene.x_I)
    replayed = replay(scene, plan, contact)
    assert replayed.shape == plan.states.shape
    assert np.max(np.abs(replayed - plan.states)[..., :2]) <= 1e-3
    assert scene.in_goal(replayed[-1])
    assert all(scene.state_problem(s) is None for s in plan.states)
    np.testing.assert_allclose(plan.durations, scene.control_dt)
    assert np.all(np.abs(plan.controls) <= scene.action_limits + 1e-12)
    for key in ("env", "contact", "seed", "solved", "planning_time_s", "goal_distance_m", "propagations", "algorithm", "content_hash"):
        assert key in plan.meta
    assert plan.meta["goal_distance_m"] <= cfg.goal_fraction * scene.goal_radius  # well inside the disc
    # the target's path: at least the straight line from its start to where the plan leaves it, and the sum of its steps
    assert plan.meta["target_path_m"] >= np.linalg.norm(plan.states[-1, 1, :2] - plan.states[0, 1, :2]) - 1e-12
    assert plan.meta["target_path_m"] == pytest.approx(sum(np.hypot(*(b - a)[1, :2]) for a, b in zip(plan.states, plan.states[1:])))
    assert len(plan) <= plan.meta["steps_searched"]
    # another contact model does not reproduce the plan: the replay really uses the model
    if contact == "weld":
        other = replay(scene, plan, "quasistatic")
        assert np.max(np.abs(other - plan.states)) > 1e-3


def test_same_seed_same_plan_in_fresh_processes(scenes):
    cfg = PlannerConfig(contact="weld", time_limit=LIMIT)
    a, _ = plan_scene(scenes["env1"], cfg, 1)
    b, _ = plan_scene(scenes["env1"], cfg, 1)
    c, _ = plan_scene(scenes["env1"], cfg, 2)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.controls, b.controls)
    assert a.meta["content_hash"] == b.meta["content_hash"] != c.meta["content_hash"]


def test_attempts_keep_the_shortest_of_the_searches_and_attempt_one_is_the_seed_itself(scenes):
    scene, cfg = scenes["env1"], PlannerConfig(contact="weld", time_limit=LIMIT)
    seeds = attempt_seeds(0, 3)
    assert seeds[0] == 0 and len(set(seeds)) == 3 and all(0 <= s < 2**31 for s in seeds)
    singles = [plan_scene(scene, cfg, s)[0] for s in seeds]
    best, stats = plan_scene(scene, replace(cfg, attempts=3), 0)
    assert stats.attempt_steps == [len(p) for p in singles]
    shortest = min(range(3), key=lambda k: (len(singles[k]), k))
    assert stats.search_seed == seeds[shortest] and best.meta["search_seed"] == seeds[shortest]
    np.testing.assert_array_equal(best.states, singles[shortest].states)
    assert len(best) == min(stats.attempt_steps) and scene.in_goal(replay(scene, best, "weld")[-1])
    assert best.meta["seed"] == 0 and best.meta["steps"] == len(best)


def test_no_plan_within_the_limit_raises_with_the_best_distance(scenes):
    with pytest.raises(PlanningFailed, match=r"best goal distance 0\.\d+ m"):
        plan_scene(scenes["env3"], PlannerConfig(contact="quasistatic", time_limit=0.05), 0)


def test_cache_reuses_a_plan_and_plans_anew_when_scene_or_planner_change(scenes, tmp_path):
    scene = scenes["env1"]
    cfg = PlannerConfig(contact="weld", time_limit=LIMIT)
    first = get_plan(scene, cfg, 0, tmp_path)
    assert first.meta["cache_hit"] is False
    folder = cache_folder(scene, cfg, 0, tmp_path)
    assert (folder / "plan.npz").is_file() and json.loads((folder / "plan.json").read_text())["solved"]
    again = get_plan(scene, replace(cfg, time_limit=5.0), 0, tmp_path)  # the limit is not part of the key
    assert again.meta["cache_hit"] is True
    np.testing.assert_array_equal(again.states, first.states)
    other_planner = replace(cfg, target_weight=2.0)
    assert cache_folder(scene, other_planner, 0, tmp_path) != folder
    assert get_plan(scene, other_planner, 0, tmp_path).meta["cache_hit"] is False
    moved_goal = load_scene("env1", ["env.goal.position=[0.5,0.58]"])
    assert cache_folder(moved_goal, cfg, 0, tmp_path) != folder
    assert cache_folder(scene, cfg, 1, tmp_path) != folder
    assert len(list(tmp_path.glob("*/plan.npz"))) == 2


def test_planner_kpiece_group_selects_kpiece_for_300_s_with_every_other_key_of_pcrrt():
    from leaper.compose import compose_typed
    from leaper.config import PlanCommand

    kp = compose_typed("plan", PlanCommand, ["planner=kpiece", "planner.contact=weld"]).planner
    default = compose_typed("plan", PlanCommand, []).planner
    assert (kp.algorithm, kp.contact, kp.time_limit, default.algorithm, default.time_limit) == ("kpiece", "weld", 300.0, "rrt", 60.0)
    assert replace(kp, algorithm="rrt", contact=default.contact, time_limit=default.time_limit) == default


def test_shortcut_removes_a_transit_detour_and_keeps_the_pushes(scenes):
    """A plan with a 10-step detour of the hand in front of it comes back no longer than the plan
    itself, replays exactly from x_I and still ends inside the planner's goal."""
    from leaper.planning.physics import PushingModel
    from leaper.planning.rollout import rollout
    from leaper.planning.shortcut import shortcut

    scene = scenes["env1"]
    cfg = PlannerConfig(contact="weld", time_limit=LIMIT)
    plan, _ = plan_scene(scene, cfg, 0)
    model = PushingModel(scene, "weld", cfg.substeps, cfg.clearance)
    detour = np.array([[-0.2, 0.0, 0.0]] * 5 + [[0.2, 0.0, 0.0]] * 5)
    controls = np.concatenate([detour, plan.controls])
    states, invalid = rollout(model, scene.x_I, controls, np.ones(len(controls), dtype=int), scene.control_dt)
    assert not invalid and len(controls) == len(plan) + 10
    short_states, short_controls = shortcut(model, scene, states, controls, cfg.goal_fraction * scene.goal_radius)
    assert len(short_controls) <= len(plan)
    replayed, invalid = rollout(model, scene.x_I, short_controls, np.ones(len(short_controls), dtype=int), scene.control_dt)
    assert not invalid
    np.testing.assert_array_equal(replayed, short_states)
    assert scene.goal_distance(short_states[-1].reshape(4, 3)) <= cfg.goal_fraction * scene.goal_radius
    assert np.all(np.abs(short_controls) <= scene.action_limits + 1e-9)
    assert plan.meta["steps_searched"] >= len(plan)


def test_the_cache_key_is_the_scene_as_the_planner_sees_it_and_the_planner_config():
    """Simulator settings (threads, randomisation, observation noise and velocities, start noise, horizon) do not replan."""
    from leaper.planning.cache import cache_key

    cfg = PlannerConfig()
    base = cache_key(load_scene("env1"), cfg, 0)
    for same in (["env.physics.threads=1"], ["env.randomisation.enabled=false"], ["env.obs_noise.enabled=true"],
                 ["env.obs_velocities=true"], ["env.start_noise.position=0.03"], ["env.horizon=60"]):
        assert cache_key(load_scene("env1", same), cfg, 0) == base, same
    assert cache_key(load_scene("env1", ["env.goal.position=[0.5,0.55]"]), cfg, 0) != base
    assert cache_key(load_scene("env1"), replace(cfg, clearance=0.0), 0) != base
    assert cache_key(load_scene("env1"), cfg, 1) != base
    assert cache_key(load_scene("env1", ["env.physics.timestep=0.001"]), cfg, 0) == base
    # planner.select=executable chooses among the attempts by running them in MuJoCo: its model settings count there
    executable = replace(cfg, select="executable")
    base = cache_key(load_scene("env1"), executable, 0)
    assert cache_key(load_scene("env1", ["env.physics.threads=1", "env.randomisation.enabled=false"]), executable, 0) == base
    assert cache_key(load_scene("env1", ["env.physics.timestep=0.001"]), executable, 0) != base


def test_under_select_executable_the_cache_key_follows_the_code_of_the_mujoco_episodes(monkeypatch):
    """A fix to the open-loop controller changes which attempt select=executable keeps: those plans are planned
    again, the others stay cached."""
    from dataclasses import replace
    from pathlib import Path

    from leaper.planning import cache
    from leaper.planning.config import PlannerConfig

    steps, executable = PlannerConfig(), replace(PlannerConfig(), select="executable")
    before = cache.planner_code_version(steps), cache.planner_code_version(executable)
    read = Path.read_bytes
    monkeypatch.setattr(Path, "read_bytes", lambda self: read(self) + (b"# edited" if self.name == "controllers.py" else b""))
    after = cache.planner_code_version(steps), cache.planner_code_version(executable)
    assert after[0] == before[0] and after[1] != before[1]
