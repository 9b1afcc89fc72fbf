"""How much of a plan MuJoCo executes open-loop: for choosing among planner.attempts.

The planner's 2-D pushing model and MuJoCo agree on each segment of a plan (from each knot of the six Env 3 QS plans
trained on, at rest in nominal physics, one segment ends with the target 1.5 mm from the next knot on the median, 4.3 mm
at the 90th percentile, 2.2 cm at most: `benchmarks/segment_fidelity.py`), but a plan executed open-loop adds up
those errors, and how fast they grow differs from plan to plan. `executable_states` runs the paper's open-loop
controller (`OpenLoopController`: the hand tracks the plan's hand states) in the scene's nominal MuJoCo model,
without observation noise, from each of the plan's reset states at rest, on through the plan's rest (the same
episodes as `leaper eval controller=open_loop eval.start=plan eval.randomise=false eval.obs_noise=false`);
`executable_fraction` is the fraction of those episodes that end in the goal disc. On the nine Env 3 QS plans trained on
before (docs/results.md), the plan learned best from S (0.81) was also the one executable from the most states (0.70;
the others 0.08-0.30). `planner.select=executable` keeps the solved attempt with the largest fraction (fewest steps
among equals). Tested forward on Env 3 seed 2 (8 attempts) it kept a 138-step plan executable from 0.60 of its states,
which QS LeaPER learned to only 0.07 from S (the 0.81 plan, given to the same learner seed: 0.68), so it is an option.
It uses only the nominal model the learner trains in, never the randomised physics of an episode.
Cost: an Env 3 attempt of 100-300 steps takes 0.1-1 CPU-min (at most 100 of its states are tried).
"""

from __future__ import annotations

import numpy as np

from leaper.planning.plan import Plan
from leaper.scene import Scene

NUM_ENVS = 20  # MuJoCo environments stepped as a batch (as leaper eval's default)
SETTLE_STEPS = 10  # control steps each episode runs on after its plan's end, the hand held still
MAX_STATES = 100  # at most this many of the plan's states are tried (every k-th, evenly spread, the last included)


def executable_states(scene: Scene, plan: Plan, max_states: int = MAX_STATES) -> dict[int, bool]:
    """Plan state index -> whether the open-loop plan's rest, from that state at rest in nominal MuJoCo, ends in the goal.

    Every k-th of the plan's reset states (k = ceil(n / max_states), counted back from the last) is tried. An episode
    from knot i runs for the plan's remaining control steps plus SETTLE_STEPS; episodes of similar length are
    batched, so a plan of T steps costs about T^2 / 2k MuJoCo steps (`leaper eval controller=open_loop
    eval.start=plan` runs each for the whole plan's length instead, and agrees: the held hand moves nothing).
    """
    from leaper.control.controllers import OpenLoopController, knot_steps, plan_horizon
    from leaper.envs.rearrangement import RearrangementEnv
    from leaper.evaluation import evaluate

    ids = plan.reset_state_ids(scene)
    stride = -(-len(ids) // max_states)
    ids = ids[::-1][::stride][::-1]
    steps = knot_steps(plan, scene.control_dt)
    controller = OpenLoopController(scene, plan, horizon=plan_horizon(scene, plan))
    env = RearrangementEnv(scene, num_envs=min(NUM_ENVS, len(ids)), seed=0, randomise=False, obs_noise=False)
    out: dict[int, bool] = {}
    try:
        for b in range(0, len(ids), env.num_envs):  # ids ascend, so each batch's first episode is its longest
            batch = ids[b : b + env.num_envs]
            env.horizon = int(steps[-1] - steps[batch[0]]) + SETTLE_STEPS
            r = evaluate(env, controller, len(batch), 0, starts=plan.states[batch], start_ids=batch)
            out.update({e.start_index: e.success for e in r.per_episode})
    finally:
        env.close()
    return out


def executable_fraction(scene: Scene, plan: Plan, max_states: int = MAX_STATES) -> float:
    """The fraction of the tried plan states (executable_states) from which the open-loop rest reaches the goal."""
    return float(np.mean(list(executable_states(scene, plan, max_states).values())))
