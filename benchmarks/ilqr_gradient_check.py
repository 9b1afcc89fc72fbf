"""Why the plan solve stalls: iLQR's gradient against central differences of the true total cost.

  .venv/bin/python benchmarks/ilqr_gradient_check.py --plan PLAN.npz [--env env1] [--model shipped|smoothed]
      [--timestep 0.01] [--solref-timeconst 0] [--coords pose|full] [--fd-eps 0.002] [--steps 0 5 20 40 -10 -1]
      [--deltas 1e-6 1e-4] [--out JSON]

Solves the plan (the plan solve of `controller=ilqr`: the plan's controls as the start, the tracking
cost of conf/controller/ilqr.yaml) on one of two iLQR models, then, at the solve's end:
- the adjoint gradient dJ/dU[t, j] of the total cost that iLQR's backward pass works with (its
  Jacobians A, B propagated back from the cost; the box QP and regularisation aside);
- central differences (J(U + d e) - J(U - d e)) / 2d of the cost of rolling the controls out, at two
  sizes d, for the controls of the chosen steps (one-sided at a control bound, as MuJoCo clamps there).
Where the cost is smooth in a control, the two differences agree with each other and with the
adjoint; where they disagree with each other by orders of magnitude the cost is rough in it at that
scale, and no gradient step can be trusted there.

Models (`--model`):
- shipped: what `leaper eval controller=ilqr` does, rollouts on the scene's 2 ms MuJoCo step and
  derivatives on the `--timestep` one (the controller's fd_timestep);
- smoothed: rollouts and derivatives both on one smoothed MuJoCo model, `--timestep` and optionally
  soft contacts (`--solref-timeconst` > 0 overrides every contact's solref time constant), so the
  line search and the derivatives see the same map. Not what the controller does: a test of
  whether a smoother model alone lets the plan solve converge.
Prints JSON (and writes it to --out).
"""

from __future__ import annotations

import argparse
import copy
import json
import os

import numpy as np


def adjoint_gradient(dynamics, cost, X, U) -> np.ndarray:
    """dJ/dU [T, nu] through the linearised dynamics along (X, U): the gradient iLQR's backward pass sees."""
    from leaper.control.ilqr import _errors, linearize_all

    A, B = linearize_all(dynamics, X, U)
    dX = _errors(dynamics, cost, X)
    dU = U - cost.u_ref
    lam = cost.Q_f @ dX[-1]
    g = np.zeros_like(U)
    for t in range(len(U) - 1, -1, -1):
        g[t] = cost.R[t] @ dU[t] + B[t].T @ lam
        lam = cost.Q[t] @ dX[t] + A[t].T @ lam
    return g


def cost_differences(dynamics, cost, x0, U, t: int, j: int, delta: float, u_max: np.ndarray) -> float:
    """Central (one-sided at a bound) difference of the rolled-out total cost in control U[t, j]."""
    from leaper.control.ilqr import rollout

    hi, lo = U.copy(), U.copy()
    hi[t, j] = min(U[t, j] + delta, u_max[j])
    lo[t, j] = max(U[t, j] - delta, -u_max[j])
    J = lambda V: cost.total(dynamics, rollout(dynamics, x0, V), V)
    return float((J(hi) - J(lo)) / (hi[t, j] - lo[t, j]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--plan", required=True)
    ap.add_argument("--env", default="env1")
    ap.add_argument("--model", default="shipped", choices=["shipped", "smoothed"])
    ap.add_argument("--timestep", type=float, default=0.01)
    ap.add_argument("--solref-timeconst", type=float, default=0.0)
    ap.add_argument("--coords", default="pose", choices=["pose", "full"])
    ap.add_argument("--fd-eps", type=float, default=2e-3)
    ap.add_argument("--iterations", type=int, default=100)
    ap.add_argument("--max-seconds", type=float, default=600.0)
    ap.add_argument("--steps", type=int, nargs="+", default=[0, 5, 20, 40, -10, -1])
    ap.add_argument("--deltas", type=float, nargs="+", default=[1e-6, 1e-4])
    ap.add_argument("--out", default=None)
    args = ap.parse_args()

    import mujoco

    from leaper.cli.common import machine
    from leaper.compose import compose_typed
    from leaper.config import EvalCommand
    from leaper.control.controllers import nominal_model, plan_horizon, tracking_problem
    from leaper.control.ilqr import ilqr
    from leaper.control.mujoco_dynamics import MuJoCoDynamics
    from leaper.io import write_json_atomic
    from leaper.planning.plan import Plan
    from leaper.scene import Scene

    cfg = compose_typed("eval", EvalCommand, [f"env={args.env}", "controller=ilqr", "env.physics.threads=1"])
    scene, plan, c = Scene.from_config(cfg.env), Plan.load(args.plan), cfg.controller
    model = nominal_model(scene)
    if args.model == "smoothed":
        smooth = copy.deepcopy(model)
        smooth.opt.timestep = args.timestep
        if args.solref_timeconst > 0:
            smooth.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_OVERRIDE
            smooth.opt.o_solref[:] = [args.solref_timeconst, 1.0]
            smooth.opt.o_margin = 0.0
        dyn = MuJoCoDynamics(smooth, int(round(scene.control_dt / args.timestep)), args.fd_eps, threads=1, coords=args.coords)
    else:
        dyn = MuJoCoDynamics(model, int(round(scene.control_dt / model.opt.timestep)), args.fd_eps, threads=1, coords=args.coords,
                             fd_timestep=args.timestep)
    cost = tracking_problem(scene, plan, c, dyn, plan_horizon(scene, plan))
    mus = []
    r = ilqr(dyn, cost, cost.x_ref[0], cost.u_ref, max_iterations=args.iterations, tol=c.tol, u_min=-scene.action_limits,
             u_max=scene.action_limits, max_seconds=args.max_seconds, callback=lambda i, J, mu: mus.append(mu))
    g = adjoint_gradient(dyn, cost, r.X, r.U)
    T = len(r.U)
    checks = []
    for t in sorted({s % T for s in args.steps}):
        for j in range(r.U.shape[1]):
            fd = {f"{d:g}": cost_differences(dyn, cost, r.X[0], r.U, t, j, d, scene.action_limits) for d in args.deltas}
            checks.append({"step": t, "control": j, "adjoint": float(g[t, j]), "differences": fd})
    tq = dyn.target_qpos
    out = {
        "benchmark": "ilqr_gradient_check", "env": args.env, "plan_path": args.plan, "horizon": T, "model": args.model,
        "timestep": args.timestep, "solref_timeconst": args.solref_timeconst, "coords": args.coords, "fd_eps": args.fd_eps,
        "solve": {**r.summary(), "final_mu": mus[-1] if mus else None},
        "final_target_to_goal_m": float(np.linalg.norm(r.X[-1][tq : tq + 2] - scene.goal)),
        "gradient_checks": checks,
        "machine": machine(), "load_avg": list(os.getloadavg()),
    }
    print(json.dumps(out, indent=2))
    if args.out:
        write_json_atomic(args.out, out)


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
