"""`leaper eval`'s job: resolve the plan or checkpoint, build the controller, evaluate, and write
`eval.rrd`, `rollouts.mcap` and then `eval.json` (last, atomically: a folder with an `eval.json`
holds a complete evaluation). The evaluation itself is `leaper.evaluation.evaluate`.
"""

from __future__ import annotations

import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

from leaper.errors import ArtifactError, ConfigError
from leaper.evaluation import EvalResult, evaluate
from leaper.io import write_json_atomic

if TYPE_CHECKING:
    from leaper.config import EvalCommand
    from leaper.planning.plan import Plan


def check_inputs(cfg: "EvalCommand") -> None:
    """Input errors of `leaper eval`, raised before any run folder exists (leaper/cli/eval.py calls it per job)."""
    name = cfg.controller.name
    if cfg.eval.start == "plan" and name == "ilqr":
        raise ConfigError("eval.start=plan is for controller=policy or open_loop (ilqr solves around its plan from the plan's "
                          "first state); use eval.start=S")
    if name == "policy":
        if cfg.checkpoint is None:
            raise ConfigError("controller=policy needs checkpoint=<run folder of leaper train or a checkpoint file>")
        if not Path(cfg.checkpoint).exists():
            raise ArtifactError(f"checkpoint={cfg.checkpoint}: no such file or folder")
        if cfg.eval.start == "plan" and cfg.plan is None:
            _train_run_plan(cfg.checkpoint)
    if cfg.plan is not None:  # any controller: a policy reads it too with eval.start=plan
        from leaper.planning.plan import Plan

        Plan.load(cfg.plan).check_env(cfg.env.name)


def _train_run_plan(checkpoint: str) -> Path:
    """The plan.npz a `leaper train` run keeps (the plan it reset from), for a run folder or a checkpoint in it."""
    ckpt = Path(checkpoint)
    folder = ckpt if ckpt.is_dir() else ckpt.parent.parent  # <run>/checkpoints/final.pt
    if not (folder / "plan.npz").is_file():
        raise ArtifactError(f"eval.start=plan: {checkpoint} has no plan.npz beside it (a HER run, or a bare checkpoint); "
                            "give plan=<plan.npz>")
    return folder / "plan.npz"


def resolve_plan(cfg: "EvalCommand", scene) -> "Plan | None":
    """plan=, else (controller=policy with eval.start=plan) the train run's plan.npz, else the planner's cached plan.
    None for a policy evaluated from S (it needs no plan)."""
    from leaper.planning.plan import plan_for

    path = cfg.plan
    if path is None and cfg.controller.name == "policy":
        if cfg.eval.start != "plan":
            return None
        path = _train_run_plan(cfg.checkpoint)
    return plan_for(scene, cfg.planner, cfg.plan_seed, cfg.cache_dir, path)


def run_eval(cfg: "EvalCommand", run_dir: Path) -> EvalResult:
    from leaper.control.controllers import make_controller, plan_horizon
    from leaper.envs.rearrangement import RearrangementEnv
    from leaper.scene import Scene

    run_dir = Path(run_dir)
    scene = Scene.from_config(cfg.env)
    plan = resolve_plan(cfg, scene)
    horizon = scene.horizon if cfg.controller.name == "policy" else plan_horizon(scene, plan)
    t0 = time.perf_counter()
    controller = make_controller(cfg.controller, scene, plan=plan, checkpoint=cfg.checkpoint, horizon=horizon)
    setup_s = time.perf_counter() - t0
    env = RearrangementEnv(scene, num_envs=min(cfg.eval.num_envs, cfg.eval.episodes), seed=cfg.seed,
                           randomise=cfg.eval.randomise, obs_noise=cfg.eval.obs_noise)
    env.horizon = horizon  # plan-following baselines run as long as their plan (see plan_horizon)
    starts = start_ids = None
    if cfg.eval.start == "plan":  # the plan's valid reset states, as `leaper train` resets to them
        start_ids = plan.reset_state_ids(scene)
        starts = plan.states[start_ids]
    t_eval = time.perf_counter()

    def progress(done: int, successes: int) -> None:
        if cfg.progress and done < cfg.eval.episodes:  # the last batch is the result line's
            print(f"leaper eval: {done}/{cfg.eval.episodes} episodes, {successes} successes, "
                  f"{(time.perf_counter() - t_eval) / 60:.1f} min", file=sys.stderr, flush=True)

    try:
        result = evaluate(env, controller, cfg.eval.episodes, cfg.seed, cfg.eval.action_delay, starts=starts, start_ids=start_ids,
                          first_episode=cfg.eval.first_episode, on_batch=progress)
    finally:
        env.close()
    result.settings.update(controller_setup_s=setup_s, checkpoint=cfg.checkpoint, controller_config=asdict(cfg.controller))
    if start_ids is not None:
        result.settings["start_states"] = len(start_ids)  # the plan's valid reset states (eval.episodes / this = passes)
    if plan is not None:
        result.settings["plan"] = {k: plan.meta.get(k) for k in ("path", "env", "contact", "seed", "solved", "goal_distance_m")}
        result.settings["plan"]["steps"] = len(plan)
    info = getattr(controller, "info", None)
    if callable(info):
        result.settings["controller_info"] = info()
    from leaper.viz.eval_viz import write_eval_recording, write_rollouts_mcap

    n_rec = min(cfg.eval.record_episodes, result.episodes)
    write_eval_recording(run_dir / "eval.rrd", scene, result, plan, n_rec, recording_id=run_dir.name)
    write_rollouts_mcap(run_dir / "rollouts.mcap", scene, result, n_rec)
    write_json_atomic(run_dir / "eval.json", result.to_json())
    return result
