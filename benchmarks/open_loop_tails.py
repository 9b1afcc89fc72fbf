"""From which of its states MuJoCo executes a plan open-loop, beside what the learner made of that plan.

For each training run folder given as NAME=FOLDER (one that keeps `plan.npz`, `eval.json` and `from_plan.json`),
runs the paper's open-loop controller from each of the plan's reset states at rest through the plan's rest, in the
scene's nominal MuJoCo model without observation noise (`leaper.planning.executable.executable_states` with every
state tried: the episodes of `leaper eval controller=open_loop eval.start=plan eval.randomise=false
eval.obs_noise=false`, which `planner.select=executable` counts), and writes per plan the open-loop fraction, its
value over the plan's four quarters (its reset states in order), the same
quarters of the policy's success from those states (`from_plan.json`), the policy's success from S (`eval.json`),
and over all plans Spearman's rho between the open-loop fraction and the success from S:

    python benchmarks/open_loop_tails.py protocol_s0=benchmarks/results/env3_s0/leaper ... \\
        --out benchmarks/results/env3_open_loop_tails.json
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.stats import permutation_test, rankdata, spearmanr

from leaper.config import scene_config
from leaper.errors import ArtifactError
from leaper.planning.executable import executable_states
from leaper.planning.plan import Plan
from leaper.scene import Scene


def quarters(values: list[float]) -> list[float]:
    """Means over the four quarters of a plan's states in order: state i of n in quarter ceil(4 (i + 1) / n) - 1, as
    the tables of docs/results.md count them (a quarter's last state is the one that reaches k n / 4)."""
    v = np.asarray(values, dtype=float)
    q = -(-4 * (np.arange(len(v)) + 1) // len(v)) - 1
    return [round(float(v[q == k].mean()), 2) for k in range(4)]


def run_json(path: Path) -> dict:
    """A JSON file of a train run folder; an unreadable one is a one-line ArtifactError (plan_quarters.py reads with it too)."""
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ArtifactError(f"cannot read {path} ({type(e).__name__}); give train run folders that keep plan.npz, eval.json "
                            "and from_plan.json (leaper eval ... eval.start=plan)") from None


def tails(run: Path) -> dict:
    plan = Plan.load(run / "plan.npz")
    scene = Scene.from_config(scene_config(plan.meta["env"]))
    ids = plan.reset_state_ids(scene)
    try:  # the policy's results first: minutes of MuJoCo episodes follow
        policy = {r["start_index"]: r["success_rate"] for r in run_json(run / "from_plan.json")["by_start_index"]}
        from_s = float(run_json(run / "eval.json")["success_rate"])
    except (KeyError, TypeError) as e:
        raise ArtifactError(f"{run}: from_plan.json or eval.json lacks {e}; give leaper eval's eval.json files") from None
    if missing := [i for i in ids if i not in policy]:
        raise ArtifactError(f"{run}/from_plan.json has no episodes from plan states {missing[:5]}...: evaluate with "
                            f"eval.start=plan and eval.episodes a multiple of the plan's {len(ids)} reset states")
    if len(ids) < 4:
        raise ArtifactError(f"{run}: a plan of {len(ids)} reset states has no four quarters")
    t0 = time.perf_counter()
    by_state = executable_states(scene, plan, max_states=len(plan.states))
    ok = [by_state[i] for i in ids]
    return {
        "plan": str(run / "plan.npz"), "steps": len(plan), "open_loop_successes": int(sum(ok)), "states": len(ids),
        "open_loop_fraction": round(float(np.mean(ok)), 3), "open_loop_quarters": quarters(ok),
        "policy_from_plan_quarters": quarters([policy[i] for i in ids]), "policy_success_from_S": from_s,
        "open_loop_by_state": "".join("1" if s else "0" for s in ok), "wall_s": round(time.perf_counter() - t0),
    }


def spearman(x: list[float], y: list[float], resamples: int = 100_000) -> dict:
    """Spearman's rho with a permutation p-value (two-sided, over pairings): with ten plans and tied successes the
    t approximation `spearmanr` reports is too small (nine plans: 0.046 against 0.057 by permutation)."""
    ry = rankdata(y)

    def rho(v, axis=-1):
        rv = rankdata(v, axis=axis)
        a, b = rv - rv.mean(axis=axis, keepdims=True), ry - ry.mean()
        return (a * b).sum(axis=axis) / np.sqrt((a * a).sum(axis=axis) * (b * b).sum())

    test = permutation_test((np.asarray(x, dtype=float),), rho, permutation_type="pairings", n_resamples=resamples,
                            vectorized=True, random_state=0)
    rank = spearmanr(x, y)
    return {"rho": round(float(rank.statistic), 3), "p_permutation": round(float(test.pvalue), 4),
            "p_t_approximation": round(float(rank.pvalue), 4), "resamples": resamples}


def main(argv=None) -> None:
    from leaper.cli.common import machine

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", help="NAME=RUN_FOLDER")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--commit", default="", help="the commit the runs' code came from, recorded in the output")
    a = p.parse_args(argv)
    runs: dict[str, Path] = {}
    for item in a.runs:
        name, _, folder = item.partition("=")
        if not folder:
            raise ArtifactError(f"{item!r}: give each run as NAME=FOLDER")
        if name in runs:
            raise ArtifactError(f"{name!r} is given twice: give each run a name of its own")
        runs[name] = Path(folder)
    plans = {}
    for name, folder in runs.items():
        plans[name] = tails(folder)
        print(name, plans[name]["open_loop_fraction"], plans[name]["policy_success_from_S"], flush=True)
    frac = [r["open_loop_successes"] / r["states"] for r in plans.values()]  # unrounded: rounding could tie plans
    s_success = [r["policy_success_from_S"] for r in plans.values()]
    rho = spearman(frac, s_success) if len(plans) > 2 else None
    out = {
        "command": "python benchmarks/open_loop_tails.py " + " ".join(a.runs),
        "commit": a.commit,
        "machine": machine(),
        "seed": 0,
        "note": "one open-loop episode per plan state, nominal physics, no observation noise: does the plan's rest from "
                "that state reach the goal in MuJoCo; policy columns from each run's from_plan.json (2 episodes per state, "
                "randomised) and eval.json (100 from S)",
        "spearman_fraction_vs_success_from_S": rho,
        "plans": plans,
    }
    a.out.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
