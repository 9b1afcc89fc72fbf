"""The paper's CartPole study, from O to the three panels' figures (the library half of `leaper ablate`).

1. pi* from the shared iLQR, O = the states of its rollouts from S (`leaper.ablation.optimal`).
2. Every (panel, ratio) of the config is a mixture of S, U and O (`leaper.ablation.mixtures`);
   each distinct mixture is trained once per seed with the project's DDPG+HER
   (`leaper.ablation.training`), in `ablate.workers` processes, and scored every `eval_every`
   episodes by KL(rho_pi || O) and the success rate from S (`leaper.ablation.evaluation`).
3. The run folder gets `ablation.csv` (one row per panel, ratio, seed and evaluation point),
   `ablation_<panel>.png/.svg`, `ablation.rrd`, `optimal.npz` (O) and `summary.json`.
   Partial results go to `ablation.partial.csv` while jobs finish; `ablation.csv` appears, whole,
   only at the end.

Here: the distinct trainings behind a config (`plan_jobs`), their rows, summaries, figures and the
KL reference. The run itself (processes, run folder, recording) is leaper/cli/ablate_job.py;
`ablate.collect=<folder>` there merges the `ablation.csv` of every job of a Hydra multirun.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from leaper.ablation.config import AblationConfig
from leaper.ablation.distributions import OptimalStates, kl_features
from leaper.ablation.evaluation import KLReference
from leaper.ablation.mixtures import PANELS, mixture_key
from leaper.envs.cartpole import CartPoleEnv

COLUMNS = ("panel", "lambda", "ratio", "w_start", "w_uniform", "w_optimal", "seed",
           "episodes", "env_steps", "updates", "kl", "success_rate", "wall_s")


@dataclass
class Job:
    """One distinct reset mixture trained with one seed (shared by every (panel, ratio) that names it)."""

    weights: dict[str, float]
    seed: int
    settings: list[tuple[str, float]]

    @property
    def key(self) -> tuple:
        return (mixture_key(self.weights), self.seed)


def plan_jobs(cfg: AblationConfig, base_seed: int) -> list[Job]:
    """The distinct (mixture, seed) trainings behind the configured settings, each listing its settings."""
    jobs: dict[tuple, Job] = {}
    for seed in range(base_seed, base_seed + cfg.seeds):
        for panel, ratio in cfg.settings():
            w = PANELS[panel].weights(ratio)
            job = jobs.setdefault((mixture_key(w), seed), Job(weights=w, seed=seed, settings=[]))
            job.settings.append((panel, ratio))
    return list(jobs.values())


def setting_rows(job: Job, curve: list[dict]) -> list[dict]:
    """ablation.csv rows of one finished job: its curve, once per (panel, ratio) it stands for."""
    rows = []
    for panel, ratio in job.settings:
        for point in curve:
            rows.append({
                "panel": panel, "lambda": PANELS[panel].text, "ratio": ratio,
                "w_start": job.weights["start"], "w_uniform": job.weights["uniform"], "w_optimal": job.weights["optimal"],
                "seed": job.seed, **{k: point[k] for k in ("episodes", "env_steps", "updates", "kl", "success_rate", "wall_s")},
            })
    return rows


def summarise(rows: list[dict], threshold: float = 0.8) -> list[dict]:
    """Per (panel, ratio): seeds, final KL and success (means), mean KL and success over the curve, episodes to `threshold`."""
    out = []
    for panel, ratio in sorted({(r["panel"], float(r["ratio"])) for r in rows}):
        sel = [r for r in rows if r["panel"] == panel and float(r["ratio"]) == ratio]
        per_seed: dict[int, list[dict]] = {}
        for r in sel:
            per_seed.setdefault(int(r["seed"]), []).append(r)
        finals, reach = [], []
        for pts in per_seed.values():
            pts.sort(key=lambda r: int(r["episodes"]))
            finals.append((float(pts[-1]["kl"]), float(pts[-1]["success_rate"])))
            hit = [int(p["episodes"]) for p in pts if float(p["success_rate"]) >= threshold]
            reach.append(hit[0] if hit else None)
        out.append({
            "panel": panel, "lambda": PANELS[panel].text, "ratio": ratio, "weights": PANELS[panel].weights(ratio),
            "seeds": len(per_seed), "final_kl": float(np.mean([f[0] for f in finals])),
            "final_success_rate": float(np.mean([f[1] for f in finals])),
            "mean_kl": float(np.mean([float(r["kl"]) for r in sel])),
            "mean_success_rate": float(np.mean([float(r["success_rate"]) for r in sel])),
            f"episodes_to_{threshold:g}": reach,
        })
    return out


def kl_reference(optimal: OptimalStates, env: CartPoleEnv, cfg: AblationConfig, rng: np.random.Generator) -> KLReference:
    return KLReference(optimal_states=kl_features(optimal.states), knn_points=optimal.kl_points(rng, cfg.kl_reference),
                       low=env.bounds[0], high=env.bounds[1], estimator=cfg.kl_estimator, bins=cfg.kl_bins,
                       smoothing=cfg.kl_smoothing, k=cfg.kl_k)
