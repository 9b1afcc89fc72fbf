"""Episodes to 80 % evaluation success: LeaPER (alpha 0.5) vs vanilla HER (alpha 0), several seeds.

Each run trains with the shipped config (`leaper train`'s defaults, Env 1 unless --env) and stops
at the first evaluation (20 episodes from S, randomised physics, every 100 episodes) at or above
--threshold, or at --max-episodes. Runs go to a small process pool (one torch thread and one
MuJoCo thread each), results are written after every run to benchmarks/results/ as JSON.
The plan of a run is the planner's cached plan for (scene, planner config, seed), as `leaper
train` uses it; --plan scripted uses the hand-scripted push instead (then the JSON says so).

  nice -n 10 .venv/bin/python benchmarks/sample_efficiency.py --seeds 0 1 2 --alphas 0.5 0 --workers 2
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

RESULTS = Path(__file__).parent / "results"


def learning_settings(cfg) -> dict:
    """The settings that change what is learned per episode, recorded with every run so that runs
    of different settings are never summarised together (sample_efficiency_summary.py)."""
    return {"agent.action_l2": cfg.agent.action_l2, "train.num_envs": cfg.train.num_envs,
            "train.updates_per_cycle": cfg.train.updates_per_cycle, "agent.batch_size": cfg.agent.batch_size}


def one_run(env: str, alpha: float, seed: int, max_episodes: int, threshold: float, plan_source: str, overrides: list[str]) -> dict:
    import numpy as np
    import torch

    torch.set_num_threads(1)
    from leaper.compose import compose_typed
    from leaper.config import TrainCommand
    from leaper.envs.rearrangement import RearrangementEnv
    from leaper.learning.reset import ResetDistribution
    from leaper.cli.train_job import plan_reset_states, resolve_plan
    from leaper.learning.trainer import Trainer
    from leaper.scene import Scene

    cfg = compose_typed("train", TrainCommand, [f"env={env}", f"reset.alpha={alpha}", f"seed={seed}",
                                                f"train.episodes={max_episodes}", "env.physics.threads=1", *overrides])
    scene = Scene.from_config(cfg.env)
    plan_info = None
    plan_states = None
    if alpha > 0:
        if plan_source == "scripted":
            from leaper.learning.scripted import scripted_push_plan

            plan = scripted_push_plan(scene)
        else:
            plan = resolve_plan(cfg, scene)
        plan_states = plan_reset_states(plan, scene)
        plan_info = {k: plan.meta.get(k) for k in ("contact", "algorithm", "seed", "solved", "goal_distance_m", "planning_time_s")}
        plan_info["states"] = len(plan_states)
    env_seed, eval_seed = (int(s.generate_state(1)[0]) for s in np.random.SeedSequence(seed).spawn(2))
    train_env = RearrangementEnv(scene, num_envs=cfg.train.num_envs, seed=env_seed, threads=1)
    eval_env = RearrangementEnv(scene, num_envs=cfg.train.eval_episodes, seed=eval_seed, threads=1)
    resets = ResetDistribution.from_config(cfg.reset, start=train_env.sample_start, plan=plan_states)
    trainer = Trainer(train_env, eval_env, resets, cfg.agent, cfg.train, seed=seed, meta={"env": scene.name})
    reached = {"episodes": None}
    settings = learning_settings(cfg)

    class StopAtThreshold:
        def on_metrics(self, row):
            if reached["episodes"] is None and row["episodes"] > 0 and row["success_rate"] >= threshold:
                reached["episodes"] = row["episodes"]

    trainer.callbacks = [StopAtThreshold()]
    t0 = time.time()
    history = trainer.train(max_episodes, should_stop=lambda: reached["episodes"] is not None)
    return {"env": env, "alpha": alpha, "seed": seed, "episodes_to_threshold": reached["episodes"],
            "trained_episodes": trainer.counters["episodes"], "wall_s": round(time.time() - t0, 1),
            "updates": trainer.counters["updates"], "plan": plan_info, "settings": settings,
            "curve": [(r["episodes"], r["success_rate"]) for r in history]}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="env1")
    ap.add_argument("--alphas", type=float, nargs="+", default=[0.5, 0.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--max-episodes", type=int, default=3000)
    ap.add_argument("--threshold", type=float, default=0.8)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--plan", choices=["planner", "scripted"], default="planner")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("overrides", nargs="*", help="extra `leaper train` overrides, e.g. train.updates_per_cycle=40")
    args = ap.parse_args(argv)
    out = args.out or RESULTS / f"sample_efficiency_{args.env}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    jobs = [(a, s) for s in args.seeds for a in args.alphas]  # interleaved: partial results stay balanced
    report = {"benchmark": "sample_efficiency", "env": args.env, "threshold": args.threshold, "max_episodes": args.max_episodes,
              "plan_source": args.plan, "overrides": args.overrides, "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
              "load_at_start": os.getloadavg()}, "workers": args.workers, "runs": [], "started": time.time()}

    def write():
        by_alpha = {}
        for r in report["runs"]:
            by_alpha.setdefault(str(r["alpha"]), []).append(r["episodes_to_threshold"])
        report["summary"] = {a: {"episodes_to_threshold": v, "all_reached": all(e is not None for e in v)} for a, v in by_alpha.items()}
        tmp = out.with_name(f".{out.name}.tmp")
        tmp.write_text(json.dumps(report, indent=1) + "\n")
        tmp.replace(out)

    with ProcessPoolExecutor(args.workers) as pool:
        futures = [pool.submit(one_run, args.env, a, s, args.max_episodes, args.threshold, args.plan, args.overrides) for a, s in jobs]
        for f in as_completed(futures):
            r = f.result()
            report["runs"].append(r)
            print(json.dumps({k: r[k] for k in ("alpha", "seed", "episodes_to_threshold", "trained_episodes", "wall_s")}), flush=True)
            write()
    report["finished"] = time.time()
    write()
    print(json.dumps(report["summary"], indent=1))


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
