"""How a plan moves the target, and what the learner made of its states: the weld-plan diagnostic.

For each train run folder given (one that keeps its `plan.npz` and `plan_states.csv`), counts the plan
steps in which the target moves towards the hand's side (d(target) . (target - hand) < 0, measured from
the hand's centre: a heuristic for a pull, which the weld model allows and pushing cannot do; a push
off-centre, e.g. with a finger beside the target, can count too), the target's lowest y (how near the
table's near edge the plan drags it), and the mean of the run's last per-state success estimates over
the states each step starts from, pulled or not. Prints one JSON object per run.

    python benchmarks/plan_pulls.py benchmarks/results/env1_s0/{leaper,weld} benchmarks/results/env2_s0/{leaper,weld}
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

from leaper.planning.plan import Plan


STILL = 1e-4  # m per plan step below which the target counts as not moving


def pulls(states: np.ndarray, still: float = STILL) -> np.ndarray:
    """Per plan step: 1 where the target moves towards the hand's side, 0 where away, nan where it stays."""
    hand, target = states[:-1, 0, :2], states[:-1, 1, :2]
    move = states[1:, 1, :2] - target
    out = (np.einsum("ij,ij->i", move, target - hand) < 0).astype(float)
    out[np.linalg.norm(move, axis=1) < still] = np.nan
    return out


def summary(run: Path) -> dict:
    states = Plan.load(run / "plan.npz").states.reshape(-1, 4, 3)
    rows = list(csv.DictReader((run / "plan_states.csv").open()))
    last = max(int(r["episodes"]) for r in rows)
    estimate = np.full(len(states), np.nan)
    for r in rows:
        if int(r["episodes"]) == last:
            estimate[int(r["state"])] = float(r["success_estimate"])
    p = pulls(states)
    pulled = np.nan_to_num(p) > 0

    def mean(x):  # None (JSON null) for no states
        return round(float(np.nanmean(x)), 3) if len(x) and not np.all(np.isnan(x)) else None

    return {
        "run": str(run), "plan_states": len(states), "steps_moving_target": int((~np.isnan(p)).sum()),
        "steps_pulling_target": int(pulled.sum()), "target_min_y_m": round(float(states[:, 1, 1].min()), 3),
        "at_episodes": last,
        "success_estimate_from_pulled": mean(estimate[:-1][pulled]),
        "success_estimate_from_others": mean(estimate[:-1][~pulled]),
        "success_estimate_all": mean(estimate),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="train run folders with plan.npz and plan_states.csv")
    for run in ap.parse_args().runs:
        print(json.dumps(summary(run)))


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
