"""How much of a plan MuJoCo executes open-loop (planner.select=executable), and which attempt is kept."""

from dataclasses import replace

import numpy as np
import pytest

from leaper.learning.scripted import scripted_push_plan
from leaper.planning import PlannerConfig, plan_scene
from leaper.planning.executable import executable_fraction, executable_states
from leaper.planning.pcrrt import attempt_seeds
from leaper.planning.plan import Plan
from leaper.scene import HAND, TARGET


def test_a_plan_recorded_in_mujoco_executes_from_every_state_and_one_that_misses_only_from_the_goal(scene1):
    plan = scripted_push_plan(scene1)  # the states are MuJoCo's own, so its rest executes from each of them
    assert all(executable_states(scene1, plan).values()) and executable_fraction(scene1, plan) == 1.0
    # The same plan with the hand's path 15 cm beside the target's: the hand passes it by, so only the states whose
    # target already lies in the goal disc still end there.
    side = np.array([-1.0, 1.0]) * (scene1.goal - scene1.x_I[TARGET, :2])[::-1]
    states = plan.states.copy()
    states[:, HAND, :2] += 0.15 * side / np.linalg.norm(side)
    missing = Plan(states=states, controls=plan.controls, durations=plan.durations, meta=dict(plan.meta))
    ok = executable_states(scene1, missing)
    in_goal = {i: bool(scene1.in_goal(s)) for i, s in enumerate(missing.states) if i in ok}
    assert ok == in_goal and 0 < sum(ok.values()) < len(ok)
    assert executable_fraction(scene1, missing) == pytest.approx(sum(ok.values()) / len(ok))


def test_select_executable_keeps_the_attempt_executable_from_the_most_states(scene1):
    cfg = PlannerConfig(time_limit=120.0, attempts=3, select="executable")
    chosen, stats = plan_scene(scene1, cfg, 0)
    singles = [plan_scene(scene1, replace(cfg, attempts=1, select="steps"), s)[0] for s in attempt_seeds(0, 3)]
    fractions = [executable_fraction(scene1, p) for p in singles]
    assert stats.attempt_executable == fractions and stats.attempt_steps == [len(p) for p in singles]
    best = min(range(3), key=lambda k: (-fractions[k], len(singles[k]), k))
    np.testing.assert_array_equal(chosen.states, singles[best].states)
    assert chosen.meta["executable_fraction"] == fractions[best] and chosen.meta["attempt_executable"] == fractions
    fewest = min(range(3), key=lambda k: (len(singles[k]), k))
    assert best != fewest  # here the rule keeps another plan than planner.select=steps would (measured: 0.31 / 0.40 / 0.87)


def test_executable_states_are_the_episodes_of_leaper_eval_open_loop_from_the_plan_states(scene1):
    """The selection's shorter, batched episodes give state for state what `leaper eval controller=open_loop
    eval.start=plan eval.randomise=false` gives, on a plan with states it executes from and states it does not."""
    from leaper.control.controllers import OpenLoopController, plan_horizon
    from leaper.envs.rearrangement import RearrangementEnv
    from leaper.evaluation import evaluate

    plan = scripted_push_plan(scene1)
    states = plan.states.copy()
    states[: len(plan) // 2, HAND, 0] += 0.12  # the first half's hand beside the target: those states miss
    mixed = Plan(states=states, controls=plan.controls, durations=plan.durations, meta=dict(plan.meta))
    ids = mixed.reset_state_ids(scene1)
    env = RearrangementEnv(scene1, num_envs=4, randomise=False, obs_noise=False, threads=1)
    env.horizon = plan_horizon(scene1, mixed)
    r = evaluate(env, OpenLoopController(scene1, mixed, horizon=env.horizon), len(ids), 0,
                 starts=mixed.states[ids], start_ids=ids)
    env.close()
    by_eval = {e.start_index: e.success for e in r.per_episode}
    assert executable_states(scene1, mixed, max_states=len(ids)) == by_eval
    assert 0 < sum(by_eval.values()) < len(ids)
    few = executable_states(scene1, mixed, max_states=5)  # every k-th state, counted back from the last
    assert 3 <= len(few) <= 5 and max(few) == ids[-1] and all(few[i] == by_eval[i] for i in few)
