"""Wall time of `leaper ablate`'s default study, from one measured training of its default budget.

Trains one mixture (S alone) with the default conf/ablate.yaml settings in this process (one
torch thread, like each of the study's workers), then extrapolates: the study runs `jobs`
distinct trainings, `workers` at a time, so its wall time is about ceil(jobs / workers) times one
training (plus O's iLQR, ~1 s). Prints JSON. Run it on an otherwise idle machine for a CI-like
number; the machine's load average is reported with it.

    .venv/bin/python benchmarks/ablation_budget.py [overrides...]
"""

from __future__ import annotations

import json
import math
import os
import sys
import time

import numpy as np


def main(overrides: list[str]) -> dict:
    import torch

    from leaper.ablation.optimal import optimal_state_distribution
    from leaper.ablation.study import kl_reference, plan_jobs
    from leaper.ablation.training import train_mixture
    from leaper.compose import compose_typed
    from leaper.config import AblateCommand
    from leaper.envs.cartpole import CartPoleEnv

    torch.set_num_threads(1)
    cmd = compose_typed("ablate", AblateCommand, overrides)
    cfg = cmd.ablate
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    env = CartPoleEnv(cmd.env)
    rng = np.random.default_rng(cfg.optimal.seed)
    optimal, _ = optimal_state_distribution(env, cfg.optimal, rng)
    reference = kl_reference(optimal, env, cfg, rng)
    t_optimal = time.perf_counter() - t0
    t0 = time.perf_counter()
    curve = train_mixture({"start": 1.0, "uniform": 0.0, "optimal": 0.0}, cmd.seed, cmd.env, cmd.agent, cfg,
                          optimal.trajectories, reference)
    t_job = time.perf_counter() - t0
    jobs = len(plan_jobs(cfg, cmd.seed))
    rounds = math.ceil(jobs / min(cfg.workers, jobs))
    return {
        "episodes_per_training": cfg.episodes, "updates_per_training": curve[-1]["updates"],
        "training_s": round(t_job, 1), "updates_per_s": round(curve[-1]["updates"] / t_job, 1),
        "optimal_s": round(t_optimal, 2), "jobs": jobs, "workers": cfg.workers,
        "predicted_study_s": round(t_optimal + rounds * t_job, 0),
        "loadavg_start": load0, "loadavg_end": os.getloadavg(), "cpus": os.cpu_count(),
        "note": "one training alone in this process; with `workers` trainings at once each is as fast only on an idle machine",
    }


if __name__ == "__main__":
    # Overrides are Hydra's, not argparse's; answer --help with this docstring instead of
    # composing "--help" as an override and failing on it.
    if any(a in ("-h", "--help") for a in sys.argv[1:]):
        print(__doc__)
        sys.exit(0)
    from leaper.cli.common import run_script

    run_script(lambda: print(json.dumps(main(sys.argv[1:]), indent=2)))
