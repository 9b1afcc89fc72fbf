"""Planning time of PC-RRT per env x contact model: N seeded trials each, JSON on stdout.

    nice .venv/bin/python benchmarks/planning_time.py --trials 10 --time-limit 60 --jobs 2 > planning_time.json
    nice .venv/bin/python benchmarks/planning_time.py --envs env3 --contacts quasistatic --algorithm kpiece --trials 3

Each trial is one `plan_scene` call (its own process, seed = trial index), so `--jobs 2` runs
two trials at a time, one per core. Times are OMPL's solve() wall time in the child
(`planning_time_s`, the paper's measure) and its CPU time (`cpu_s`, less sensitive to other load);
a trial that does not solve within the limit counts as the limit in the percentiles.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from leaper.errors import PlanningFailed


def load_scene(name: str):
    """The scene as `leaper plan env=<name>` composes it (a scene file has a defaults list: Hydra, not a bare merge)."""
    from leaper.config import scene_config
    from leaper.scene import Scene

    return Scene.from_config(scene_config(name))


def trial(scene, cfg, seed: int) -> dict:
    from leaper.planning import plan_scene

    try:
        plan, stats = plan_scene(scene, cfg, seed)
        return {"seed": seed, "solved": True, "planning_time_s": stats.planning_time_s, "cpu_s": stats.cpu_s,
                "steps": len(plan), "propagations": stats.propagations, "simulated": stats.simulated}
    except PlanningFailed:
        return {"seed": seed, "solved": False, "planning_time_s": cfg.time_limit, "cpu_s": None, "steps": None}


def summary(rows: list[dict], limit: float) -> dict:
    t = np.array([r["planning_time_s"] if r["solved"] else limit for r in rows])
    cpu = np.array([r["cpu_s"] for r in rows if r["solved"]])
    steps = [r["steps"] for r in rows if r["solved"]]
    return {
        "trials": len(rows),
        "solved_share": float(np.mean([r["solved"] for r in rows])),
        "median_s": float(np.median(t)),
        "p80_s": float(np.percentile(t, 80)),
        "mean_s": float(np.mean(t)),
        "max_s": float(np.max(t)),
        "median_cpu_s_solved": float(np.median(cpu)) if len(cpu) else None,
        "median_plan_steps": float(np.median(steps)) if steps else None,
        "trials_detail": rows,
    }


def main(argv=None) -> int:
    from leaper.planning.config import PlannerConfig

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", default="env1,env2,env3")
    ap.add_argument("--contacts", default="quasistatic,weld")
    ap.add_argument("--algorithm", default="rrt")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--jobs", type=int, default=2, help="trials at a time (one per core)")
    ap.add_argument("--seed0", type=int, default=0, help="first seed (trial k uses seed0 + k)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="another planner.* value, e.g. max_control_steps=20")
    args = ap.parse_args(argv)
    extra = {}
    for item in args.set:
        key, value = item.split("=", 1)
        extra[key] = type(getattr(PlannerConfig(), key))(value)
    out = {"algorithm": args.algorithm, "planner_overrides": extra, "time_limit_s": args.time_limit, "jobs": args.jobs, "cpus": os.cpu_count(),
           "load_avg_start": os.getloadavg(), "cells": {}}
    t0 = time.time()
    for env in args.envs.split(","):
        scene = load_scene(env)
        for contact in args.contacts.split(","):
            cfg = PlannerConfig(contact=contact, algorithm=args.algorithm, time_limit=args.time_limit, **extra).validate()
            with ThreadPoolExecutor(args.jobs) as pool:
                rows = list(pool.map(lambda s: trial(scene, cfg, s), range(args.seed0, args.seed0 + args.trials)))
            cell = summary(rows, args.time_limit)
            out["cells"][f"{env}/{contact}"] = cell
            print(f"{env}/{contact}: median {cell['median_s']:.2f} s, p80 {cell['p80_s']:.2f} s, "
                  f"solved {cell['solved_share']:.0%}", file=sys.stderr, flush=True)
    out["load_avg_end"] = os.getloadavg()
    out["wall_s"] = time.time() - t0
    json.dump(out, sys.stdout, indent=2)
    print()
    return 0


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
