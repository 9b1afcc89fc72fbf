"""Does iLQR's feedback help on a rearrangement plan? One plan solve, then the LQR gains of its final
trajectory at several regularisations, each evaluated from S (prints JSON).

  .venv/bin/python benchmarks/ilqr_feedback.py [--env env1] [--plan PLAN.npz] [--episodes 32] [--iterations 60]
      [--max-seconds 400] [--smoothing 8 [--smoothing-scale 1]] [--fractions 0 0.01 1] [--out benchmarks/results/ilqr_feedback_env1.json]

`leaper eval controller=ilqr` applies u = U*[t] + K[t] (x - X*[t]) with K the LQR gains at the solve's
final mu (`leaper.control.ilqr`). When the solve ends stalled, that mu is huge and K is ~0: the
controller is the open-loop U*. This benchmark asks whether any gains would have done better: it
recomputes the final trajectory's backward pass at mu = 0 and at mu = f * (mean diagonal of Q_uu) for
f in 1e-3 .. 10, and evaluates each (and K = 0) in nominal and randomised physics, same episodes
(eval seed 1000). It also reports where U* leaves the target from the plan's own start x_I. With
--smoothing N, the same gains from randomised-smoothing derivatives (the mean of N linearisations at
perturbed poses) are evaluated too.
Without --plan it uses the cached PC-RRT plan of the env (seed 0, `get_plan`).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np

from leaper.io import json_text, write_text_atomic


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--plan", default=None)
    ap.add_argument("--env", default="env1")
    ap.add_argument("--episodes", type=int, default=32)
    ap.add_argument("--iterations", type=int, default=60)
    ap.add_argument("--max-seconds", type=float, default=400.0)
    ap.add_argument("--smoothing", type=int, default=0,
                    help="also: gains of randomised-smoothing derivatives, the mean of this many linearisations at "
                         "start-noise-sized perturbations of the trajectory's poses (0: not measured)")
    ap.add_argument("--smoothing-scale", type=float, default=1.0, help="the perturbations' size, in units of S's start noise")
    ap.add_argument("--fractions", type=float, nargs="*", default=[0.0, 1e-3, 1e-2, 1e-1, 1.0, 10.0],
                    help="mu / (Q_uu scale) values of the gains to evaluate")
    ap.add_argument("--out", default=None, help="also write the JSON here")
    args = ap.parse_args()

    from leaper.cli.common import machine
    from leaper.compose import compose_typed
    from leaper.config import EvalCommand
    from leaper.control.controllers import ILQRController, plan_horizon
    from leaper.control.ilqr import _errors, backward_pass, linearize_all
    from leaper.envs.rearrangement import RearrangementEnv
    from leaper.evaluation import evaluate
    from leaper.planning.plan import plan_for
    from leaper.scene import Scene

    cfg = compose_typed("eval", EvalCommand, [f"env={args.env}", "controller=ilqr", "env.physics.threads=1",
                                              f"controller.iterations={args.iterations}", f"controller.max_seconds={args.max_seconds}"])
    scene = Scene.from_config(cfg.env)
    plan = plan_for(scene, cfg.planner, cfg.plan_seed, cfg.cache_dir, args.plan)
    horizon = plan_horizon(scene, plan)
    ctl = ILQRController(scene, plan, cfg.controller, horizon=horizon)
    r, dyn, cost = ctl.result, ctl.dynamics, ctl.cost
    tq = dyn.target_qpos
    out = {"benchmark": "ilqr_feedback", "env": args.env, "plan_steps": len(plan.controls), "horizon": horizon,
           "episodes": args.episodes, "eval_seed": 1000, "solve": r.summary(),
           "solve_final_mu": r.regularization,
           "solve_target_goal_distance_m_from_x_I": float(np.linalg.norm(r.X[-1][tq : tq + 2] - scene.goal)),
           "goal_radius_m": scene.goal_radius, "variants": []}
    A, B = linearize_all(dyn, r.X, r.U)
    dX = _errors(dyn, cost, r.X)
    lim = scene.action_limits
    scale = backward_pass(A, B, cost, dX, r.U - cost.u_ref, 0.0, r.U, -lim, lim).quu_scale
    out["quu_scale"] = scale
    K_solve = r.K.copy()
    models = [("", A, B)]
    if args.smoothing:
        # Randomised smoothing (Suh et al. 2022): the mean Jacobian over perturbed poses is the Jacobian of
        # the dynamics averaged over those perturbations, which blurs contact's switches. The perturbation
        # is S's own size (cfg.env.start_noise: position per axis, yaw) on every body's pose, rates untouched.
        rng = np.random.default_rng(0)
        noise = cfg.env.start_noise
        sigma = args.smoothing_scale * np.tile([noise.position, noise.position, noise.yaw], 4)
        t0 = time.perf_counter()
        As, Bs = [], []
        for _ in range(args.smoothing):
            dx = np.zeros((len(r.U), dyn.n))
            dx[:, :12] = rng.uniform(-1, 1, (len(r.U), 12)) * sigma
            Xp = np.stack([dyn.perturb(x, d) for x, d in zip(r.X[: len(r.U)], dx)])
            a, b = linearize_all(dyn, np.concatenate([Xp, r.X[len(r.U):]]), r.U)
            As.append(a)
            Bs.append(b)
        models.append((f"smoothed ({args.smoothing} samples), ", np.mean(As, 0), np.mean(Bs, 0)))
        out["smoothing"] = {"samples": args.smoothing, "scale": args.smoothing_scale,
                            "perturbation": "uniform, scale x S's start noise per pose axis",
                            "seconds": time.perf_counter() - t0}
    grid = [("solve", "", A, B)] + [(f, name, a, b) for name, a, b in models for f in args.fractions] + [("zero", "", A, B)]
    for frac, model, A_, B_ in grid:
        if frac == "solve":
            K, label = K_solve, "the solve's final mu (leaper eval)"
        elif frac == "zero":
            K, label = np.zeros_like(K_solve), "K = 0 (open-loop U*)"
        else:
            bp = backward_pass(A_, B_, cost, dX, r.U - cost.u_ref, frac * scale, r.U, -lim, lim)
            if bp is None:
                out["variants"].append({"mu_over_quu": frac, "derivatives": model or "finite differences",
                                        "error": "Q_uu not positive definite"})
                continue
            K, label = bp.K, f"{model}mu = {frac:g} x Q_uu scale"
        r.K = K
        row = {"gains": label, "gain_abs_max": float(np.abs(K).max())}
        if frac not in ("solve", "zero"):
            row["mu_over_quu"] = frac
            row["derivatives"] = model.rstrip(", ") or "finite differences"
        for rand in (False, True):
            env = RearrangementEnv(scene, num_envs=8, seed=1000, randomise=rand, obs_noise=False)
            env.horizon = horizon
            e = evaluate(env, ctl, args.episodes, 1000, 0)
            key = "randomised" if rand else "nominal"
            row[key] = {"successes": e.successes, "success_rate": e.success_rate, "mean_final_distance_m": e.mean_final_distance}
        out["variants"].append(row)
        print(json.dumps(row), flush=True)
    out.update(machine=machine(), load=list(os.getloadavg()), python=platform.python_version(), time=time.strftime("%Y-%m-%d %H:%M"))
    text = json_text(out)
    print(text, end="")
    if args.out:
        write_text_atomic(args.out, text)  # whole or not at all: no half-written result


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
