"""`evaluate` and `leaper eval`: seeded paired episodes, Wilson interval, artifacts, one-line errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

from leaper.control.controllers import OpenLoopController
from leaper.envs.rearrangement import RearrangementEnv
from leaper.evaluation import evaluate
from leaper.learning.scripted import scripted_push_plan
from leaper.stats import wilson_interval


class StandStill:
    name = "stand_still"

    def reset(self, env, mask=None, start_index=None):
        pass

    def act(self, obs, t):
        return np.zeros((len(obs["observation"]), 3))


@pytest.fixture(scope="module")
def plan_file(scene1, tmp_path_factory):
    folder = tmp_path_factory.mktemp("plan")
    scripted_push_plan(scene1).save(folder)
    return folder / "plan.npz"


def test_episodes_do_not_depend_on_the_batch_size(scene1):
    results = []
    for b in (1, 3):
        env = RearrangementEnv(scene1, num_envs=b, randomise=True, threads=1)
        results.append(evaluate(env, StandStill(), episodes=4, seed=7))
        env.close()
    a, b = results
    np.testing.assert_allclose(a.states, b.states)  # same start states and physics per episode
    assert [e.physics for e in a.per_episode] == [e.physics for e in b.per_episode]
    assert a.per_episode[0].physics != a.per_episode[1].physics  # and physics is randomised per episode
    assert a.successes == 0 and a.success_rate == 0.0  # standing still never pushes the target to the goal
    assert (a.ci90_low, a.ci90_high) == pytest.approx(wilson_interval(0, 4))


class Recorder(StandStill):
    """Stands still and keeps the masks evaluate resets it with."""

    def __init__(self):
        self.masks = []

    def reset(self, env, mask=None, start_index=None):
        self.masks.append(None if mask is None else mask.tolist())


def test_shards_are_exactly_the_episodes_of_one_run_and_the_padding_is_marked(scene1):
    env = RearrangementEnv(scene1, num_envs=3, randomise=True, threads=1)
    whole = evaluate(env, StandStill(), episodes=5, seed=7)
    rec = Recorder()
    shards = [evaluate(env, rec, episodes=2, seed=7, first_episode=0), evaluate(env, rec, episodes=3, seed=7, first_episode=2)]
    env.close()
    np.testing.assert_allclose(np.concatenate([s.states for s in shards]), whole.states)
    assert [e.episode for s in shards for e in s.per_episode] == [0, 1, 2, 3, 4]
    assert [e.physics for s in shards for e in s.per_episode] == [e.physics for e in whole.per_episode]
    assert [s.settings["first_episode"] for s in shards] == [0, 2]
    # each batch of 3 tells the controller which envs hold episodes that count (the rest pad a partial batch)
    assert rec.masks == [[True, True, False], [True, True, True]]


def test_open_loop_plan_reaches_the_goal_and_an_action_delay_is_applied(scene1):
    plan = scripted_push_plan(scene1)
    env = RearrangementEnv(scene1, num_envs=2, randomise=False, threads=1)
    ok = evaluate(env, OpenLoopController(scene1, plan), episodes=2, seed=0)
    late = evaluate(env, OpenLoopController(scene1, plan), episodes=2, seed=0, action_delay=3)
    env.close()
    assert ok.successes == 2 and ok.mean_final_distance < scene1.goal_radius
    for e, traj in zip(ok.per_episode, ok.states):  # each episode's final C-state: the one its final distance is measured in
        np.testing.assert_array_equal(e.final, traj[-1])
        assert scene1.goal_distance(np.asarray(e.final)[None])[0] == pytest.approx(e.final_distance)
    # With a 3-step delay the hand stands still for 3 steps first.
    np.testing.assert_allclose(late.states[:, 3, 0], late.states[:, 0, 0], atol=1e-4)
    assert not np.allclose(ok.states[:, 3, 0], ok.states[:, 0, 0], atol=1e-4)
    assert late.settings["action_delay"] == 3


def leaper(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "leaper.cli.main", "eval", *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_leaper_eval_writes_eval_json_rrd_and_mcap(plan_file, tmp_path):
    run = tmp_path / "run"
    # a shard (episodes 2-4) in two batches, the second padded
    p = leaper("env=env1", "controller=open_loop", f"plan={plan_file}", "eval.episodes=3", "eval.first_episode=2", "eval.num_envs=2",
               f"hydra.run.dir={run}")
    assert p.returncode == 0, p.stderr
    assert "leaper eval: 2/3 episodes, " in p.stderr  # progress after the first batch
    data = json.loads((run / "eval.json").read_text())
    assert [e["episode"] for e in data["per_episode"]] == [2, 3, 4]
    for key in ("controller", "env", "episodes", "success_rate", "ci90_low", "ci90_high", "mean_final_distance", "per_episode", "seed", "settings"):
        assert key in data
    assert data["controller"] == "open_loop" and data["env"] == "env1" and data["episodes"] == 3
    assert data["settings"]["randomise"] is True and len(data["per_episode"]) == 3
    assert data["ci90_low"] <= data["success_rate"] <= data["ci90_high"]

    from rerun.chunk import RrdReader

    entities = {c.entity_path for c in RrdReader(str(run / "eval.rrd")).stream().to_chunks()}
    assert "/plan/target" in entities and any(e.startswith("/eval/targets/") for e in entities)
    from leaper.viz.common import read_mcap

    topics = read_mcap(run / "rollouts.mcap")
    assert len(topics) == 3 and all(len(m) == data["settings"]["horizon"] + 1 for m in topics.values())
    assert sorted(topics) == [f"/eval/episode_{i:04d}" for i in (2, 3, 4)]


@pytest.mark.parametrize("args, message", [
    (["controller=policy"], "checkpoint"),
    (["controller=policy", "checkpoint=/nonexistent/run"], "no such file"),
    (["controller=teleport"], "controller=teleport"),
    (["controller=open_loop", "plan=/nonexistent/plan.npz"], "no plan"),
    (["eval.start=middle"], "eval.start=middle: unknown"),
    (["eval.first_episode=-1"], "eval.first_episode=-1: must be >= 0"),
    (["controller=ilqr", "eval.start=plan"], "eval.start=plan is for controller=policy or open_loop"),
    (["controller=policy", "checkpoint=RUN_WITHOUT_PLAN", "eval.start=plan"], "has no plan.npz"),
    (["controller=policy", "checkpoint=RUN_WITHOUT_PLAN", "eval.start=plan", "plan=/nonexistent/plan.npz"], "no plan"),
])
def test_bad_input_fails_with_one_line_and_no_run_folder(tmp_path, args, message):
    (tmp_path / "her_run" / "checkpoints").mkdir(parents=True)  # a train run folder without plan.npz (a HER run)
    args = [a.replace("RUN_WITHOUT_PLAN", str(tmp_path / "her_run")) for a in args]
    run = tmp_path / "run"
    p = leaper("env=env1", *args, f"hydra.run.dir={run}")
    assert p.returncode != 0
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], p.stderr
    assert not run.exists()


def test_a_plan_for_another_env_is_refused(plan_file, tmp_path):
    run = tmp_path / "run"
    p = leaper("env=env2", "controller=ilqr", f"plan={plan_file}", f"hydra.run.dir={run}")
    assert p.returncode != 0 and "made for env1" in p.stderr and not (run / "eval.json").exists()


def test_episodes_can_start_from_plan_states(scene1):
    """eval.start=plan: episode i starts at rest in plan state i mod n, and results are kept per state."""
    plan = scripted_push_plan(scene1)
    starts = plan.states[[0, len(plan) // 2, len(plan) - 1]]
    assert scene1.goal_distance(starts[-1:])[0] < scene1.goal_radius <= scene1.goal_distance(starts[:1])[0]
    env = RearrangementEnv(scene1, num_envs=2, randomise=False, threads=1)
    r = evaluate(env, StandStill(), episodes=6, seed=0, starts=starts, start_ids=[0, 5, 9])
    env.close()
    np.testing.assert_allclose(r.states[:, 0], starts[[0, 1, 2, 0, 1, 2]], atol=1e-6)  # each episode in its state
    assert [e.start_index for e in r.per_episode] == [0, 5, 9, 0, 5, 9]
    # standing still succeeds exactly where the target already lies in the goal: the plan's last state
    assert r.by_start_index() == [{"start_index": 0, "episodes": 2, "successes": 0, "success_rate": 0.0},
                                  {"start_index": 5, "episodes": 2, "successes": 0, "success_rate": 0.0},
                                  {"start_index": 9, "episodes": 2, "successes": 2, "success_rate": 1.0}]
    assert r.settings["start"] == "plan" and r.to_json()["by_start_index"] == r.by_start_index()


def test_open_loop_from_a_plan_state_executes_the_plan_from_there(scene1):
    """eval.start=plan with the open-loop plan: an episode started in plan state k tracks the plan's rest from knot k."""
    from leaper.control.controllers import knot_steps, plan_horizon

    plan = scripted_push_plan(scene1)
    k = len(plan) // 2
    env = RearrangementEnv(scene1, num_envs=2, randomise=False, threads=1)
    env.horizon = plan_horizon(scene1, plan)
    r = evaluate(env, OpenLoopController(scene1, plan, horizon=env.horizon), episodes=2, seed=0,
                 starts=plan.states[[0, k]], start_ids=[0, k])
    env.close()
    assert [e.start_index for e in r.per_episode] == [0, k] and r.successes == 2
    # j steps into the episode started at knot k the hand is where the plan's hand is j steps after knot k,
    # as it is in the episode started at the plan's start once that one reaches knot k
    steps = knot_steps(plan, scene1.control_dt)
    for i in range(k, len(plan) + 1):
        j = steps[i] - steps[k]
        np.testing.assert_allclose(r.states[1, j, 0, :2], plan.states[i, 0, :2], atol=0.01)
        np.testing.assert_allclose(r.states[1, j, 0, :2], r.states[0, steps[i], 0, :2], atol=0.01)
    # the tail ends sooner: from knot k the plan's last hand pose is reached steps[k] steps earlier
    np.testing.assert_allclose(r.states[1, steps[-1] - steps[k], 0, :2], plan.states[-1, 0, :2], atol=0.01)


def test_an_open_loop_tail_past_the_plans_end_holds_the_hand_even_when_the_plan_fills_the_horizon(scene1):
    """A plan as long as the episode: from knot k the plan's rest ends steps[k] steps before the episode does, and for
    those steps the hand is held at the plan's last pose (not driven on by the plan's last control)."""
    from leaper.control.controllers import knot_steps

    from leaper.planning.plan import Plan

    full = scripted_push_plan(scene1)
    m = int(np.flatnonzero(np.abs(full.controls[:, :2]).max(axis=1) > 0.05)[-1]) + 1  # cut off its held end: it ends moving
    plan = Plan(states=full.states[: m + 1], controls=full.controls[:m], durations=full.durations[:m], meta=dict(full.meta))
    steps = knot_steps(plan, scene1.control_dt)
    k = len(plan) // 2
    env = RearrangementEnv(scene1, num_envs=1, randomise=False, threads=1)
    env.horizon = int(steps[-1])  # the horizon is the plan's length: no padding after it unless the controller adds some
    r = evaluate(env, OpenLoopController(scene1, plan, horizon=env.horizon), episodes=1, seed=0,
                 starts=plan.states[[k]], start_ids=[k])
    env.close()
    end = int(steps[-1] - steps[k])  # the step at which the plan's rest is over
    for j in (end, env.horizon):
        np.testing.assert_allclose(r.states[0, j, 0, :2], plan.states[-1, 0, :2], atol=0.01)
