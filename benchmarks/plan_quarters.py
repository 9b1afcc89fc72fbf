"""Where along its plan a LeaPER run fails: success from each quarter of the plan against success from S.

For each train run folder given (one that keeps `eval.json`, the evaluation from S, `from_plan.json`, the
evaluation with `eval.start=plan`, and `plan.npz`), prints the success from S, from each quarter of the
plan's states (first quarter first) and the first-quarter features of the plan: plan steps before the
target first moves, the target's path, displacement and rotation, pull steps (`plan_pulls.pulls`), how
far the other cubes move, and the hand's path. Then Spearman's rho, with permutation p-values
(`open_loop_tails.spearman`, whose `quarters` split the plan as docs/results.md's tables do): over all runs
given, of success from S with each quarter's success; over the distinct plans (runs on one plan, by
`Plan.content_hash`, averaged: a feature belongs to a plan, so its learners are not independent draws of
it), of the plan's length with success from S and of each feature with the first quarter's success.
Writes the whole as JSON with `--out`; docs/results.md's numbers come from

    python benchmarks/plan_quarters.py <the 16 run folders it names> \
        --out benchmarks/results/env3_plan_quarters_211c8f7.json

With a handful of runs the correlations are rough: the JSON keeps the p-values beside them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # sibling benchmark scripts, not a package
from open_loop_tails import quarters, run_json, spearman  # noqa: E402
from plan_pulls import STILL, pulls  # noqa: E402

from leaper.errors import ArtifactError, ConfigError  # noqa: E402
from leaper.io import json_text, write_json_atomic  # noqa: E402
from leaper.planning.plan import Plan  # noqa: E402


def first_quarter_features(states: np.ndarray) -> dict:
    """Features of the plan's first quarter of steps; states are (steps, bodies, [x, y, theta]), body 1 the target."""
    q = len(states) // 4
    hand, target, others = states[:, 0, :2], states[:, 1, :2], states[:, 2:, :2]
    step = np.linalg.norm(np.diff(target, axis=0), axis=1)
    return {
        "steps_before_target_moves": int(np.argmax(step > STILL)),
        "target_path_m": round(float(step[:q].sum()), 3),
        "target_displacement_m": round(float(np.linalg.norm(target[q] - target[0])), 3),
        "target_rotation_rad": round(float(abs(states[q, 1, 2] - states[0, 1, 2])), 3),
        "pull_steps": int(np.nansum(pulls(states)[:q])),
        "other_cubes_path_m": round(float(np.linalg.norm(np.diff(others[: q + 1], axis=0), axis=2).sum()), 3),
        "hand_path_m": round(float(np.linalg.norm(np.diff(hand[: q + 1], axis=0), axis=1).sum()), 3),
    }


def summary(run: Path) -> dict:
    from_plan = run_json(run / "from_plan.json")
    plan = Plan.load(run / "plan.npz")
    states = plan.states  # (steps + 1, bodies, [x, y, yaw])
    return {
        "run": str(run), "plan": plan.content_hash()[:8], "plan_states": len(states),
        "success_from_S": run_json(run / "eval.json")["success_rate"],
        "success_by_plan_quarter": quarters([r["success_rate"] for r in sorted(
            from_plan["by_start_index"], key=lambda r: r["start_index"])]),
        "first_quarter": first_quarter_features(states),
    }


def rank_correlation(x: list[float], y: list[float]) -> dict | None:
    return spearman(x, y) if len(set(x)) > 1 and len(set(y)) > 1 else None  # undefined (null) for a constant input


def correlations(runs: list[dict]) -> dict:
    """The runs (as `summary` gives them) and the rank correlations over them and over their distinct plans."""
    from_s = [r["success_from_S"] for r in runs]
    plans = {r["plan"]: [q for q in runs if q["plan"] == r["plan"]] for r in runs}
    per_plan = [{"plan": h, "runs": len(rs), "plan_states": rs[0]["plan_states"], "first_quarter": rs[0]["first_quarter"],
                 "success_from_S": float(np.mean([q["success_from_S"] for q in rs])),
                 "first_quarter_success": float(np.mean([q["success_by_plan_quarter"][0] for q in rs]))}
                for h, rs in plans.items()]
    first = [p["first_quarter_success"] for p in per_plan]
    return {
        "runs": runs,
        "success_from_S_vs_quarter": [
            rank_correlation(from_s, [r["success_by_plan_quarter"][k] for r in runs]) for k in range(4)],
        "distinct_plans": len(per_plan),
        "plan_states_vs_success_from_S": rank_correlation([p["plan_states"] for p in per_plan],
                                                          [p["success_from_S"] for p in per_plan]),
        "feature_vs_first_quarter_success": {
            k: rank_correlation([p["first_quarter"][k] for p in per_plan], first) for k in per_plan[0]["first_quarter"]},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="train run folders with eval.json, from_plan.json and plan.npz")
    ap.add_argument("--out", type=Path, help="write the runs and correlations as one JSON file")
    args = ap.parse_args()
    if len(args.runs) < 3:
        raise ConfigError(f"{len(args.runs)} run folders given: a rank correlation needs at least 3")
    how = {"eval.json": "the run's own evaluation from S", "plan.npz": "the plan the run trained on",
           "from_plan.json": "the eval.json of `leaper eval ... plan=<its plan.npz> eval.start=plan`"}
    for run in args.runs:
        for name, what in how.items():
            if not (run / name).is_file():
                raise ArtifactError(f"no {run / name}: copy {what} there")
    runs = [summary(r) for r in args.runs]
    out = correlations(runs)
    print(json_text(out), end="")
    if args.out:
        write_json_atomic(args.out, out)


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
