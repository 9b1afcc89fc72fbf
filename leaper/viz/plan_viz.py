"""plan.rrd and plan.mcap: PC-RRT's search tree, its solution path and the plan's states, top-down."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr

from leaper.planning.plan import Plan
from leaper.scene import HAND, TARGET, Scene
from leaper.viz.common import COLOURS, McapTrajectoryWriter, log_bodies, log_scene, recording_file


def write_plan_recording(path: str | Path, scene: Scene, plan: Plan, tree_edges: np.ndarray, recording_id: str | None = None) -> Path:
    """Scene (static), the search tree as segments of the target's and hand's positions (static),
    the solution path (static), and the four bodies at every plan state on the `step` timeline."""
    path = Path(path)
    with recording_file(path, "leaper_plan", recording_id=recording_id) as rec:
        log_scene(rec, scene)
        edges = np.asarray(tree_edges, dtype=np.float64).reshape(-1, 2, 4, 3)
        if len(edges):
            for name, body, colour in (("target", TARGET, (120, 200, 130)), ("hand", HAND, (170, 170, 185))):
                rec.log(f"plan/tree/{name}", rr.LineStrips2D(edges[:, :, body, :2], colors=[colour], radii=0.0008), static=True)
        for name, body in (("target", TARGET), ("hand", HAND)):
            rec.log(f"plan/path/{name}", rr.LineStrips2D([plan.states[:, body, :2]], colors=[COLOURS[name]], radii=0.003), static=True)
        times = np.concatenate([[0.0], np.cumsum(plan.durations)])
        for t, state in enumerate(plan.states):
            rec.set_time("step", sequence=t)
            rec.set_time("time", duration=float(times[t]))
            log_bodies(rec, scene, state, entity="world/bodies")
    return path


def write_plan_mcap(path: str | Path, plan: Plan) -> Path:
    """The plan's states as `/plan` messages (control applied from each state as `control`)."""
    writer = McapTrajectoryWriter(path)
    times = np.concatenate([[0.0], np.cumsum(plan.durations)])
    controls = np.vstack([plan.controls, np.zeros((1, 3))])  # the plan ends holding still
    writer.add_trajectory("/plan", times, plan.states, extra={"control": controls})
    return writer.close()
