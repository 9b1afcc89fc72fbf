"""Evaluation rollouts of a deterministic policy on a GoalEnv, from the task's start distribution S."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from leaper.envs.base import GoalEnv


@dataclass
class EvalResult:
    episodes: int
    successes: int
    faults: int
    final_goal_distance: np.ndarray  # [episodes]
    trajectories: list[np.ndarray] = field(default_factory=list)  # C-states [T+1, *state_shape] of the first `record`

    @property
    def success_rate(self) -> float:
        return self.successes / max(1, self.episodes)


def evaluate(env: GoalEnv, act: Callable[[np.ndarray, np.ndarray], np.ndarray], episodes: int, record: int = 0) -> EvalResult:
    """Run `episodes` episodes from S (the env's own start draws and physics randomisation).

    Success is the env's `success` flag at an episode's last step (in the goal disc at the end);
    a faulted episode counts as a failure.
    """
    successes = faults = 0
    distances, trajectories = [], []
    done_eps = 0
    while done_eps < episodes:
        n = min(env.num_envs, episodes - done_eps)
        obs = env.reset(None, None)  # every env restarts; only the first n count
        keep = record - len(trajectories)
        states = [env.get_states()[:keep]] if keep > 0 else None
        for _ in range(env.horizon):
            step = env.step(act(obs["observation"], obs["desired_goal"]))
            obs = {"observation": step.obs, "desired_goal": step.desired_goal}
            if states is not None:
                states.append(env.get_states()[:keep])
            if step.done.all():
                break
        successes += int(step.success[:n].sum())
        faults += int(step.fault[:n].sum())
        distances.append(np.linalg.norm(step.achieved_goal[:n] - step.desired_goal[:n], axis=-1))
        if states is not None:
            trajectories += list(np.stack(states, axis=1)[: min(keep, n)])
        done_eps += n
    return EvalResult(episodes, successes, faults, np.concatenate(distances), trajectories)
