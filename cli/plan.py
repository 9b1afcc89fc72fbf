"""`leaper plan`: PC-RRT from the scene's x_I to its goal.

    leaper plan env=env2 planner.contact=weld seed=3
    leaper plan env=env3 planner.algorithm=kpiece planner.time_limit=120
    leaper plan --config-dir ~/my_scenes env=mine planner.contact=weld   # a scene file ~/my_scenes/env/mine.yaml
"""

from leaper.cli.common import hydra_command
from leaper.config import PlanCommand
from leaper.cli.plan_job import print_progress, run_plan
from leaper.scene import Scene


def work(cfg: PlanCommand, run_dir):
    scene = Scene.from_config(cfg.env)
    plan, stats = run_plan(
        scene,
        cfg.planner,
        cfg.seed,
        run_dir,
        progress=print_progress if cfg.progress else None,
        tree_max=cfg.rerun_tree_max,
        cache_dir=cfg.cache_dir,
    )
    if plan.scene_hash is None:  # run_plan stamps through the cache; without one (cache_dir=null), stamp here
        plan.stamp(scene).save(run_dir)
    if cfg.planner.attempts > 1:
        steps = ", ".join("unsolved" if n is None else str(n) for n in stats.attempt_steps)
        ahead = ", ".join("unsolved" if n is None else str(n) for n in stats.attempt_progress_steps)
        executable = ", ".join("unsolved" if f is None else f"{f:.2f}" for f in stats.attempt_executable)
        executable = f"; executable from {executable} of their states" if executable else ""
        print(f"plan: {cfg.planner.attempts} attempts, steps {steps}; steps to {cfg.planner.progress_fraction:g} of the way {ahead}"
              f"{executable}: kept search seed {stats.search_seed} (planner.select={cfg.planner.select})")
    print(
        f"plan: solved {scene.name} ({cfg.planner.contact}, {cfg.planner.algorithm}) in {stats.planning_time_s:.2f} s, "
        f"{len(plan)} steps, goal distance {plan.meta['goal_distance_m']:.3f} m -> {run_dir}/plan.npz"
    )


main = hydra_command("plan", PlanCommand, work)
