"""Evaluation: the success rate of any controller under randomised physics, with a 90 % Wilson interval.

One function, `evaluate(env, controller, episodes, seed)`, for the learned policy, the open-loop
plan and iLQR. Episode i draws its start state from S and its physics from the generator
`default_rng([seed, i])`, whatever the batch size: every controller evaluated with the same seed
faces exactly the same episodes (paired comparison), and no training seed touches them. So an
evaluation splits into shards: `first_episode` = f runs episodes f, f+1, ... of the same sequence,
and shards that tile 0..n-1 give exactly the episodes of one n-episode run (at the same batch size,
see EvalConfig.num_envs), which `leaper report` pools.
Success is the environment's: the target inside the goal disc at the episode's last step, with
no simulator fault.

`leaper eval` (leaper/cli/eval_job.py) and `leaper train`'s final evaluation both call it, so both
write the same eval.json schema (`EvalResult.to_json`).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Any, Callable

import numpy as np

from leaper.stats import wilson_interval



@dataclass
class EpisodeResult:
    episode: int
    success: bool
    final_distance: float  # m, target centre to goal at the last step
    min_distance: float  # m, closest the target came to the goal during the episode
    fault: bool  # the simulator reported a fault (counted as a failure)
    start: list  # the C-state [4, 3] the episode started in
    physics: dict  # the episode's physics draw (cube masses, frictions)
    start_index: int | None = None  # eval.start=plan: the index of the plan state it started in
    final: list | None = None  # the C-state [4, 3] it ended in (where a failure left the target: e.g. pressed against a wall)


@dataclass
class EvalResult:
    controller: str
    env: str
    episodes: int
    successes: int
    success_rate: float
    ci90_low: float
    ci90_high: float
    mean_final_distance: float
    faults: int
    seed: int
    settings: dict
    per_episode: list[EpisodeResult]
    wall_s: float
    states: np.ndarray = field(repr=False)  # [episodes, horizon+1, 4, 3] C-states, in per_episode's order

    def to_json(self) -> dict[str, Any]:
        d = {k: v for k, v in asdict(self).items() if k not in ("states", "per_episode")}
        if any(e.start_index is not None for e in self.per_episode):
            d["by_start_index"] = self.by_start_index()
        d["per_episode"] = [asdict(e) for e in self.per_episode]
        return d

    def by_start_index(self) -> list[dict[str, Any]]:
        """eval.start=plan: episodes and successes per plan state, the frontier of what was learned."""
        out: dict[int, dict[str, Any]] = {}
        for e in self.per_episode:
            row = out.setdefault(e.start_index, {"start_index": e.start_index, "episodes": 0, "successes": 0})
            row["episodes"] += 1
            row["successes"] += int(e.success)
        return [{**r, "success_rate": r["successes"] / r["episodes"]} for _, r in sorted(out.items())]


def episode_rng(seed: int, episode: int) -> np.random.Generator:
    return np.random.default_rng([int(seed), int(episode)])


def evaluate(env, controller, episodes: int, seed: int, action_delay: int = 0, starts: np.ndarray | None = None,
             start_ids: list[int] | None = None, first_episode: int = 0,
             on_batch: Callable[[int, int], None] | None = None) -> EvalResult:
    """Run `episodes` episodes of `controller` in `env` (batched over env.num_envs); see the module docstring.

    `action_delay` = d applies the action computed at step t at step t + d (zero velocity before):
    a stale-action robustness test beyond the paper. The env's own settings decide randomised
    physics and observation noise. `starts` [n, 4, 3] replaces S: episode i starts at rest in
    starts[i mod n] (eval.start=plan: the plan's states, as training resets use them), recorded as
    its `start_index` (start_ids[i mod n] when given: the states' indices in the plan) and passed to
    `controller.reset` (the open-loop plan then executes the plan's rest from there). `first_episode`:
    run episodes first_episode .. first_episode + episodes - 1 (a shard; ids and draws as in the whole run).
    `on_batch(done, successes)` is called after each batch (progress of a slow controller).
    """
    t0 = time.perf_counter()
    B, H = env.num_envs, env.horizon
    scene = env.scene
    states = np.empty((episodes, H + 1, *env.state_shape))
    results: list[EpisodeResult] = []
    end = first_episode + episodes
    for first in range(first_episode, end, B):
        ids = list(range(first, first + B))  # ids >= end fill a last partial batch and are dropped
        first_states = []
        for j, ep in enumerate(ids):
            rng = episode_rng(seed, ep)
            start = scene.sample_start(rng, 1) if starts is None else starts[ep % len(starts)][None]
            env.set_rng_state(rng.bit_generator.state)  # the episode's physics (and obs noise) come from its own stream
            mask = np.zeros(B, dtype=bool)
            mask[j] = True
            env.reset(states=start, mask=mask)
            first_states.append(start[0])
        start_index = None if starts is None else np.array([_start_index(ep, starts, start_ids) for ep in ids])
        controller.reset(env, np.array([ep < end for ep in ids]), start_index)  # the padding's episodes do not count
        obs = env.observe()
        traj = [env.get_states()]
        queue = [np.zeros((B, env.action_dim))] * action_delay
        min_dist = scene.goal_distance(traj[0])
        for t in range(H):
            queue.append(np.asarray(controller.act(obs, t), dtype=np.float64).reshape(B, env.action_dim))
            step = env.step(queue.pop(0))
            obs = {"observation": step.obs, "achieved_goal": step.achieved_goal, "desired_goal": step.desired_goal}
            traj.append(env.get_states())
            min_dist = np.minimum(min_dist, scene.goal_distance(traj[-1]))
        traj = np.stack(traj, axis=1)
        final = scene.goal_distance(traj[:, -1])
        for j, ep in enumerate(ids):
            if ep >= end:
                continue
            states[ep - first_episode] = traj[j]
            results.append(EpisodeResult(
                episode=ep, success=bool(step.success[j]), final_distance=float(final[j]),
                min_distance=float(min_dist[j]), fault=bool(step.fault[j]), start=first_states[j].tolist(),
                physics=env.physics[j], start_index=None if start_index is None else int(start_index[j]), final=traj[j, -1].tolist(),
            ))
        if on_batch is not None:
            on_batch(len(results), sum(r.success for r in results))
    n_ok = sum(r.success for r in results)
    low, high = wilson_interval(n_ok, episodes, 0.90)
    return EvalResult(
        controller=controller.name, env=scene.name, episodes=episodes, successes=n_ok,
        success_rate=n_ok / episodes, ci90_low=low, ci90_high=high,
        mean_final_distance=float(np.mean([r.final_distance for r in results])),
        faults=sum(r.fault for r in results), seed=int(seed),
        settings={"start": "S" if starts is None else "plan", "randomise": bool(env.randomise), "obs_noise": bool(env.obs_noise),
                  "action_delay": int(action_delay), "first_episode": int(first_episode),
                  "num_envs": B, "horizon": H, "goal_radius": scene.goal_radius},
        per_episode=results, wall_s=time.perf_counter() - t0, states=states,
    )


def _start_index(episode: int, starts: np.ndarray | None, start_ids: list[int] | None) -> int | None:
    if starts is None:
        return None
    k = episode % len(starts)
    return int(start_ids[k]) if start_ids is not None else k
