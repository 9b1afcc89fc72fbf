"""`leaper plan`'s job: plan, then write plan.rrd, plan.mcap, plan.json and plan.npz (npz last)."""

from __future__ import annotations

from pathlib import Path

from leaper.planning.cache import store_plan
from leaper.planning.config import PlannerConfig
from leaper.planning.pcrrt import PlannerStats, Progress, plan_scene
from leaper.planning.plan import Plan
from leaper.scene import Scene


def print_progress(info: dict) -> None:
    print(
        f"plan: {info['elapsed_s']:6.1f} s  tree {info['tree_size']:7d}  propagations {info['propagations']:8d}  "
        f"best goal distance {info['best_goal_distance_m']:.3f} m",
        flush=True,
    )


def run_plan(
    scene: Scene,
    planner_cfg: PlannerConfig,
    seed: int,
    run_dir: str | Path,
    progress: Progress | None = print_progress,
    tree_max: int = 20000,
    cache_dir: str | Path | None = None,
) -> tuple[Plan, PlannerStats]:
    """Plan and write the run folder's artifacts; also store the plan in `cache_dir` if given.

    On failure (`PlanningFailed`) nothing is written: a folder with plan.npz always holds a
    checked plan and its recordings.
    """
    from leaper.viz.plan_viz import write_plan_mcap, write_plan_recording

    run_dir = Path(run_dir)
    plan, stats = plan_scene(scene, planner_cfg, seed, progress=progress, tree_max=tree_max)
    write_plan_recording(run_dir / "plan.rrd", scene, plan, stats.tree_edges, recording_id=f"plan-{plan.meta['content_hash']}")
    write_plan_mcap(run_dir / "plan.mcap", plan)
    if cache_dir is not None:
        store_plan(plan, scene, planner_cfg, seed, cache_dir)
    plan.save(run_dir)
    return plan, stats
