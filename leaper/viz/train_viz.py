"""`train.rrd`: the learning curve on an `episodes` timeline and a few evaluation rollouts, top-down.

Entities: `metrics/train/*` and `metrics/eval/*` scalars (one series each, styled once), and
`rollouts/<k>/...` the scene plus the bodies of evaluation episode k at the latest evaluation,
on the `step` timeline. With `serve`, the recording is also served over gRPC so a Rerun viewer
(native or web) elsewhere can attach while training runs.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from leaper.scene import TARGET, Scene
from leaper.viz.common import log_bodies, log_scene, open_recording, rr

EVAL_KEYS = ("success_rate", "eval_goal_distance_m")
TRAIN_KEYS = ("train_success_rate", "plan_reset_fraction", "plan_frontier", "plan_learned", "loss_actor", "loss_value", "q_mean")


class TrainRecording:
    """A Trainer callback that writes the run's recording."""

    def __init__(self, path: str | Path, scene: Scene | None, recording_id: str, serve: bool = False):
        self.rec = open_recording(path, "leaper-train", recording_id=recording_id, serve=serve)
        self.scene = scene
        for key in EVAL_KEYS:
            self.rec.log(f"metrics/eval/{key}", rr.SeriesLines(names=key), static=True)
        for key in TRAIN_KEYS:
            self.rec.log(f"metrics/train/{key}", rr.SeriesLines(names=key), static=True)
        self._drawn_scene: set[int] = set()

    def on_metrics(self, row: dict) -> None:
        self.rec.set_time("episodes", sequence=int(row["episodes"]))
        self.rec.set_time("env_steps", sequence=int(row["env_steps"]))
        for group, keys in (("eval", EVAL_KEYS), ("train", TRAIN_KEYS)):
            for key in keys:
                v = row.get(key)
                if v is not None and not (isinstance(v, float) and math.isnan(v)):
                    self.rec.log(f"metrics/{group}/{key}", rr.Scalars(float(v)))

    def on_plan_states(self, episodes: int, sampler) -> None:
        """The plan-state curriculum as bar charts over plan steps: watch the frontier move back."""
        self.rec.set_time("episodes", sequence=int(episodes))
        self.rec.log("plan_states/success_estimate", rr.BarChart(np.asarray(sampler.estimates(), dtype=np.float32)))
        self.rec.log("plan_states/probability", rr.BarChart(np.asarray(sampler.probabilities(), dtype=np.float32)))

    def on_eval_rollouts(self, episodes: int, result) -> None:
        if self.scene is None or not result.trajectories:
            return
        for k, traj in enumerate(result.trajectories):
            base = f"rollouts/{k}"
            if k not in self._drawn_scene:
                log_scene(self.rec, self.scene, entity=f"{base}/world")
                self._drawn_scene.add(k)
            self.rec.set_time("episodes", sequence=int(episodes))
            path = np.asarray(traj)[:, TARGET, :2]
            self.rec.log(f"{base}/target_path", rr.LineStrips2D([path], radii=0.003))
            for t, state in enumerate(traj):
                self.rec.set_time("step", sequence=t)
                log_bodies(self.rec, self.scene, state, entity=f"{base}/world/bodies")
            self.rec.reset_time()

    def replay(self, history: list[dict]) -> None:
        """Write the curve of a resumed run's earlier rows again (the file is rewritten on reopen)."""
        for row in history:
            self.on_metrics(row)

    def close(self) -> None:
        self.rec.flush()
        rr.disconnect(recording=self.rec) if hasattr(rr, "disconnect") else None
