"""Drawings of an evaluation: target trajectories overlaid top-down (the paper's trajectory figure), and MCAP rollouts.

`eval.rrd`: the scene (`world/...`), the plan's target path (`plan/target`), every recorded
episode's target path (`eval/targets/success/<i>` green, `eval/targets/failure/<i>` red), and the
first episodes' bodies animated on the `step` timeline (`eval/episode_<i>/bodies`).
`rollouts.mcap`: one channel per episode (`/eval/episode_<i>`), one message per control step.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr

from leaper.scene import TARGET, Scene
from leaper.viz.common import McapTrajectoryWriter, log_bodies, log_scene, recording_file

SUCCESS, FAILURE, PLAN = (40, 170, 60), (215, 50, 40), (20, 20, 20)
ANIMATED = 3  # episodes whose bodies are animated step by step (the rest: target paths only)


def write_eval_recording(path: Path, scene: Scene, result, plan=None, episodes: int | None = None, recording_id: str | None = None) -> Path:
    n = result.episodes if episodes is None else min(episodes, result.episodes)
    path = Path(path)
    with recording_file(path, "leaper_eval", recording_id=recording_id) as rec:
        log_scene(rec, scene)
        if plan is not None:
            rec.log("plan/target", rr.LineStrips2D([plan.states[:, TARGET, :2]], colors=[PLAN], radii=0.003), static=True)
        for ep, states in zip(result.per_episode[:n], result.states):  # states[j]: per_episode[j] (ids start at a shard's first)
            kind = "success" if ep.success else "failure"
            path_xy = states[:, TARGET, :2]
            rec.log(f"eval/targets/{kind}/{ep.episode}",
                    rr.LineStrips2D([path_xy], colors=[SUCCESS if ep.success else FAILURE], radii=0.0015), static=True)
        for ep, states in zip(result.per_episode[: min(n, ANIMATED)], result.states):
            for t, state in enumerate(states):
                rec.set_time("step", sequence=t)
                log_bodies(rec, scene, state, entity=f"eval/episode_{ep.episode}/bodies")
        rec.log("metrics/eval/success_rate", rr.Scalars(result.success_rate), static=True)
    return path


def write_rollouts_mcap(path: Path, scene: Scene, result, episodes: int | None = None) -> Path:
    n = result.episodes if episodes is None else min(episodes, result.episodes)
    with McapTrajectoryWriter(path) as w:
        for ep, states in zip(result.per_episode[:n], result.states):
            times = np.arange(len(states)) * scene.control_dt
            w.add_trajectory(f"/eval/episode_{ep.episode:04d}", times, states,
                             extra={"goal_distance": scene.goal_distance(states),
                                    "success": [ep.success] * len(states)})
    return Path(path)
