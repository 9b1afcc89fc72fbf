"""iLQR's solve on an environment's plan: iterations, cost decrease, stop reason, seconds (prints JSON).

  .venv/bin/python benchmarks/ilqr_time.py [--env env1] [--plan PLAN.npz] [--iterations 30] [--max-seconds 60]
      [--coords pose|full] [--shooting single|multiple] [--fd-eps 0.002] [--fd-timestep 0.01] [--linearization step|chain] [--out benchmarks/results/ilqr_env1.json]

Without --plan it uses the cached PC-RRT plan of the env (seed 0, `get_plan`). Target: a converged
solve (reason converged or stationary, not stalled_no_descent/time_limit) in <= 60 s on this 2-core CPU.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from leaper.io import json_text, write_text_atomic


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--plan", default=None)
    ap.add_argument("--env", default="env1")
    ap.add_argument("--iterations", type=int, default=30)
    ap.add_argument("--linearization", default="step", choices=["step", "chain"])
    ap.add_argument("--fd-eps", type=float, default=2e-3)  # conf/controller/ilqr.yaml's fd_eps
    ap.add_argument("--coords", default="pose", choices=["pose", "full"])
    ap.add_argument("--shooting", default="single", choices=["single", "multiple"])  # iLQR, or FDDP from the plan's states
    ap.add_argument("--fd-timestep", type=float, default=0.01)  # conf/controller/ilqr.yaml's fd_timestep
    ap.add_argument("--max-seconds", type=float, default=60.0)
    ap.add_argument("--out", default=None, help="also write the JSON here")
    args = ap.parse_args()

    from leaper.compose import compose_typed
    from leaper.config import EvalCommand
    from leaper.control.controllers import ILQRController, plan_horizon
    from leaper.planning.plan import Plan
    from leaper.scene import Scene

    cfg = compose_typed("eval", EvalCommand, [f"env={args.env}", "controller=ilqr", f"controller.iterations={args.iterations}",
                                              f"controller.linearization={args.linearization}", f"controller.fd_eps={args.fd_eps}",
                                              f"controller.fd_timestep={args.fd_timestep}",
                                              f"controller.coords={args.coords}", f"controller.max_seconds={args.max_seconds}",
                                              f"controller.shooting={args.shooting}",
                                              *( [f"plan={args.plan}"] if args.plan else [] )])
    scene = Scene.from_config(cfg.env)
    if args.plan:
        plan = Plan.load(args.plan)
    else:
        from leaper.planning import get_plan

        plan = get_plan(scene, cfg.planner, cfg.plan_seed, cfg.cache_dir)
    horizon = plan_horizon(scene, plan)
    per_iter = []
    last = [time.perf_counter()]

    def progress(i, J, mu):
        now = time.perf_counter()
        per_iter.append({"iteration": i, "cost": J, "mu": mu, "seconds": now - last[0]})
        last[0] = now

    t0 = time.perf_counter()
    ctrl = ILQRController(scene, plan, cfg.controller, progress=progress, horizon=horizon)
    total = time.perf_counter() - t0
    r = ctrl.result
    out = {
        "benchmark": "ilqr_time", "env": args.env, "plan_steps": len(plan), "horizon": horizon,
        "plan_contact": plan.meta.get("contact"), "plan_path": args.plan, "linearization": args.linearization, "fd_eps": args.fd_eps,
        "fd_timestep": args.fd_timestep,
        "coords": args.coords, "shooting": args.shooting, "max_seconds": args.max_seconds, "gaps": r.gaps,
        "state_dim": int(ctrl.dynamics.n), "iterations": r.iterations, "converged": r.converged, "reason": r.reason,
        "cost_initial": r.costs[0], "cost_final": r.cost, "cost_decrease": r.summary()["cost_decrease"], "seconds_total": total,
        "seconds_per_iteration": r.seconds_per_iteration, "linearize_seconds": r.linearize_seconds, "cpu_seconds": r.cpu_seconds,
        "seconds_per_iteration_scaled_to_50_steps": r.seconds_per_iteration * 50 / horizon,
        "per_iteration": per_iter, "gain_abs_max": float(np.abs(r.K).max()),
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "loadavg_1min": os.getloadavg()[0]},
    }
    text = json_text(out)
    print(text, end="")
    if args.out:
        write_text_atomic(args.out, text)  # whole or not at all: no half-written result


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
