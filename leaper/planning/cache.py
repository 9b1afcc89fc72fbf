"""The plan cache: "the plan for this scene, contact model, planner config and seed", reused.

`get_plan` looks the plan up by a content hash of the scene's config, the planner config (less
its time limit), the seed and the planner's code (the source of the modules that decide a plan's
states), and plans anew on a miss. A changed scene, planner setting or planner code is a new key.
Folders are written atomically by `Plan.save` (npz last), so a cache entry with a plan.npz is whole.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from leaper.errors import ArtifactError
from leaper.planning.config import PlannerConfig
from leaper.planning.pcrrt import Progress, config_digest, plan_scene
from leaper.planning.plan import Plan
from leaper.scene import Scene

_PLANNER_SOURCES = ("geometry.py", "physics.py", "search.py", "pcrrt.py", "rollout.py", "shortcut.py", "progress.py", "executable.py")
# planner.select=executable chooses among the attempts by episodes in MuJoCo (executable.py), so the code of those
# episodes decides the plan too: the open-loop controller, the evaluation loop and the env.
_EXECUTABLE_SOURCES = ("../control/controllers.py", "../evaluation.py", "../envs/rearrangement.py", "../envs/mjcf.py")


def planner_code_version(planner_cfg: PlannerConfig | None = None) -> str:
    """Hash of the planner's source (and, under planner.select=executable, of the MuJoCo episodes' code): a code
    change that could change plans invalidates the cache."""
    h = hashlib.sha256()
    here = Path(__file__).parent
    extra = _EXECUTABLE_SOURCES if planner_cfg is not None and planner_cfg.select == "executable" else ()
    for name in (*_PLANNER_SOURCES, *extra):
        h.update((here / name).read_bytes())
    return h.hexdigest()[:12]


def cache_key(scene: Scene, planner_cfg: PlannerConfig, seed: int) -> str:
    return config_digest(scene, planner_cfg, seed, planner_code_version(planner_cfg))


def cache_folder(scene: Scene, planner_cfg: PlannerConfig, seed: int, cache_dir: str | Path) -> Path:
    key = cache_key(scene, planner_cfg, seed)
    return Path(cache_dir) / f"{scene.name}-{planner_cfg.contact}-{planner_cfg.algorithm}-seed{seed}-{key}"


def store_plan(plan: Plan, scene: Scene, planner_cfg: PlannerConfig, seed: int, cache_dir: str | Path) -> Path:
    folder = cache_folder(scene, planner_cfg, seed, cache_dir)
    plan.stamp(scene).meta["cache_key"] = folder.name.rsplit("-", 1)[-1]
    plan.save(folder)
    return folder


def get_plan(
    scene: Scene, planner_cfg: PlannerConfig, seed: int, cache_dir: str | Path, progress: Progress | None = None
) -> Plan:
    """The cached plan for (scene, planner config, seed), or a new one (then cached).

    Raises `PlanningFailed` when no plan is cached and the planner finds none in its time limit.
    """
    folder = cache_folder(scene, planner_cfg, seed, cache_dir)
    if (folder / "plan.npz").is_file():
        try:
            plan = Plan.load(folder)
            plan.check_scene(scene)
            plan.meta["cache_hit"] = True
            return plan
        except ArtifactError:
            pass  # a corrupt entry is planned again and overwritten
    plan, _ = plan_scene(scene, planner_cfg, seed, progress=progress)
    store_plan(plan, scene, planner_cfg, seed, cache_dir)
    plan.meta["cache_hit"] = False
    return plan
