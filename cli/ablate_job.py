"""`leaper ablate`'s job: the CartPole study's trainings in worker processes and its run folder.

The run folder gets `ablation.csv` (one row per panel, ratio, seed and evaluation point),
`ablation_<panel>.png/.svg`, `ablation.rrd`, `optimal.npz` (O) and `summary.json`. Partial results
go to `ablation.partial.csv` while jobs finish; `ablation.csv` appears, whole, only at the end.
`ablate.collect=<folder>` trains nothing: it merges the `ablation.csv` of every job of a Hydra
multirun (one setting per job) found under the folder, and draws the figures from them. The
study's pieces (jobs, rows, summaries, figures) are `leaper.ablation.study`.
"""

from __future__ import annotations

import csv
import io
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from leaper.ablation.config import AblationConfig
from leaper.ablation.evaluation import KLReference
from leaper.ablation.optimal import optimal_state_distribution, rollout_optimal_policy
from leaper.ablation.study import COLUMNS, Job, kl_reference, plan_jobs, setting_rows, summarise
from leaper.envs.cartpole import CartPoleConfig, CartPoleEnv
from leaper.errors import ArtifactError
from leaper.io import atomic_path, write_json_atomic, write_text_atomic
from leaper.learning.config import AgentConfig
from leaper.viz.ablation_plots import make_figures


def write_csv_atomic(path: Path, rows: list[dict]) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS)
    writer.writeheader()
    for r in sorted(rows, key=lambda r: (r["panel"], float(r["ratio"]), int(r["seed"]), int(r["episodes"]))):
        writer.writerow(r)
    write_text_atomic(path, buf.getvalue())


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if rows and set(COLUMNS) - set(rows[0]):
        raise ArtifactError(f"{path}: not an ablation.csv (missing columns {sorted(set(COLUMNS) - set(rows[0]))})")
    return rows



def _run_job(job: Job, env_cfg: CartPoleConfig, agent_cfg: AgentConfig, cfg: AblationConfig,
             optimal_states: np.ndarray, reference: KLReference) -> tuple[Job, list[dict]]:
    # Runs in a worker process: one torch thread each, so `workers` jobs share the cores evenly.
    import torch

    from leaper.ablation.training import train_mixture

    torch.set_num_threads(1)
    return job, train_mixture(job.weights, job.seed, env_cfg, agent_cfg, cfg, optimal_states, reference)


def run_study(env_cfg: CartPoleConfig, agent_cfg: AgentConfig, cfg: AblationConfig, seed: int, run_dir: Path,
              log=print) -> dict:
    """Train every setting, write the artifacts into `run_dir`, return the summary (also in summary.json)."""
    from leaper.viz.ablation_viz import write_recording

    run_dir = Path(run_dir)
    t0 = time.time()
    load0 = os.getloadavg()
    env = CartPoleEnv(env_cfg)
    rng = np.random.default_rng(cfg.optimal.seed)  # O and the KL reference do not change with the training seed
    optimal, result = optimal_state_distribution(env, cfg.optimal, rng)
    reference = kl_reference(optimal, env, cfg, rng)
    # The estimator's floor: pi* itself, scored like a learned policy (fresh S draws), against O.
    floor_rng = np.random.default_rng(cfg.optimal.seed + 1)
    pi_star_traj = rollout_optimal_policy(env, result, env.sample_start(floor_rng, cfg.eval_episodes))
    floor = {"kl": reference.divergence(pi_star_traj, floor_rng), "success_rate": float(env.successful(pi_star_traj).mean())}
    with atomic_path(run_dir / "optimal.npz") as tmp:
        np.savez(tmp, trajectories=optimal.trajectories, X=result.X, U=result.U, K=result.K)
    log(f"ablate: pi* from iLQR ({result.reason}, {result.iterations} iterations, {result.seconds:.1f} s): "
        f"success {optimal.success_rate:.0%} from S; O = {len(optimal.states)} states; KL(pi* || O) = {floor['kl']:.3f}")

    jobs = plan_jobs(cfg, seed)
    log(f"ablate: {len(cfg.settings())} settings x {cfg.seeds} seeds = {len(jobs)} distinct trainings "
        f"of {cfg.episodes} episodes, {min(cfg.workers, len(jobs))} at a time")
    rows: list[dict] = []
    partial = run_dir / "ablation.partial.csv"
    args = (env_cfg, agent_cfg, cfg, optimal.trajectories, reference)
    if cfg.workers == 1 or len(jobs) == 1:
        finished = (_run_job(job, *args) for job in jobs)
        pool = None
    else:
        pool = ProcessPoolExecutor(max_workers=min(cfg.workers, len(jobs)), mp_context=get_context("spawn"))
        finished = (f.result() for f in as_completed([pool.submit(_run_job, job, *args) for job in jobs]))
    try:
        for n, (job, curve) in enumerate(finished, 1):
            rows += setting_rows(job, curve)
            write_csv_atomic(partial, rows)
            last = curve[-1]
            log(f"ablate: [{n}/{len(jobs)}] S {job.weights['start']:.3g} U {job.weights['uniform']:.3g} "
                f"O {job.weights['optimal']:.3g} seed {job.seed}: KL {last['kl']:.3f}, success {last['success_rate']:.2f} "
                f"({last['wall_s']:.0f} s)")
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
    figures = make_figures(rows, run_dir)
    sources = {"optimal_states": optimal.states, "nominal": result.X, "start_low": env.start_state - env.start_noise,
               "start_high": env.start_state + env.start_noise, "bounds": env.bounds}
    write_recording(run_dir / "ablation.rrd", rows, sources)
    summary = {
        "settings": summarise(rows), "jobs": len(jobs), "episodes": cfg.episodes, "seeds": list(range(seed, seed + cfg.seeds)),
        "optimal": {"ilqr_reason": result.reason, "ilqr_iterations": result.iterations, "ilqr_seconds": result.seconds,
                    "success_rate": optimal.success_rate, "states": len(optimal.states), "kl_pi_star": floor["kl"],
                    "pi_star_success_rate": floor["success_rate"]},
        "wall_s": time.time() - t0, "workers": cfg.workers, "cpus": os.cpu_count(),
        "loadavg_start": load0, "loadavg_end": os.getloadavg(),
    }
    write_json_atomic(run_dir / "summary.json", summary)
    write_csv_atomic(run_dir / "ablation.csv", rows)
    partial.unlink(missing_ok=True)
    log(f"ablate: {len(rows)} rows -> {run_dir / 'ablation.csv'}; figures {', '.join(p.name for p in figures)}; "
        f"{run_dir / 'ablation.rrd'} ({summary['wall_s']:.0f} s)")
    return summary


def collect(folder: Path, run_dir: Path, log=print) -> dict:
    """Merge the ablation.csv files of a multirun's jobs under `folder` and draw the figures into `run_dir`."""
    from leaper.viz.ablation_viz import write_recording

    folder = Path(folder)
    if not folder.is_dir():
        raise ArtifactError(f"ablate.collect={folder}: no such folder")
    paths = sorted(p for p in folder.rglob("ablation.csv") if p.parent.resolve() != Path(run_dir).resolve())
    if not paths:
        raise ArtifactError(f"ablate.collect={folder}: no ablation.csv below it (run `leaper ablate -m ...` first)")
    merged: dict[tuple, dict] = {}
    for p in paths:
        for r in read_csv(p):
            merged[(r["panel"], float(r["ratio"]), int(r["seed"]), int(r["episodes"]))] = r
    rows = list(merged.values())
    figures = make_figures(rows, run_dir)
    write_recording(run_dir / "ablation.rrd", rows, None)
    summary = {"settings": summarise(rows), "collected_from": [str(p) for p in paths]}
    write_json_atomic(run_dir / "summary.json", summary)
    write_csv_atomic(run_dir / "ablation.csv", rows)
    log(f"ablate: merged {len(paths)} ablation.csv files ({len(rows)} rows) -> {run_dir}; figures {', '.join(p.name for p in figures)}")
    return summary
