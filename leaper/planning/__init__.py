"""PC-RRT planning: OMPL control planners through a pymunk contact model (quasistatic / weld / dynamic).

- `plan_scene(scene, planner_cfg, seed, progress=None, tree_max=0) -> (Plan, PlannerStats)`
- `get_plan(scene, planner_cfg, seed, cache_dir, progress=None) -> Plan` (content-hash cache)
- `replay(scene, plan, contact=None, substeps=None) -> states [T+1, 4, 3]` (pymunk, from x_I)

`leaper plan`'s job (the run folder's artifacts) is leaper/cli/plan_job.py.

Names are imported lazily: `leaper.config` imports `leaper.planning.config` for every command,
which should not pull in pymunk. OMPL itself is imported only in the search's own process.
"""

from importlib import import_module

_EXPORTS = {
    "Plan": "leaper.planning.plan",
    "PlannerConfig": "leaper.planning.config",
    "PlannerStats": "leaper.planning.pcrrt",
    "plan_scene": "leaper.planning.pcrrt",
    "get_plan": "leaper.planning.cache",
    "planner_code_version": "leaper.planning.cache",
    "replay": "leaper.planning.rollout",
}
__all__ = list(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'leaper.planning' has no attribute {name!r}")
