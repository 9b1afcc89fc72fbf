"""How the episodes of an evaluation failed: where the policy's misses from S are.

For each `eval.json` given (`leaper eval` or a training run's final evaluation; it keeps every episode's
closest and final goal distance, final state and physics), counts the episodes by how they ended:

- `success`: the target ends in the goal disc;
- `left_the_disc`: it entered the disc during the episode and ends outside it (pushed through or out again);
- `near_miss`: it never entered, and ends within `--near` (2 cm) of the disc's edge;
- `stalled_far`: it never came within `--far` (0.2 m) of the goal. On Env 3 this is the target held
  below the wall: from anywhere below it the goal is at least 0.31 m away;
- `other`: the rest (it came nearer than `--far` and ended further than `--near` outside the disc).

`at_table_edge` counts, among the failures, those whose target ends within 1 cm of a table edge plus half
a cube (against MuJoCo's rim). One JSON object per file on stdout, or a JSON list with `--out`.

`--associate MODE` asks which start coordinates and physics draws the episodes of MODE share: per draw (an
evaluation seed's episode: evaluations of one seed share their draws) the share of the files in which it ended
in MODE, and per feature Spearman's rho against that share, with Benjamini-Hochberg adjusted p-values over the
features compared (scipy's `spearmanr`, `false_discovery_control`):

    python benchmarks/failure_modes.py benchmarks/results/env3_plan_winner_2f5900f/s{0,2}/eval.json --associate stalled_far
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.stats import false_discovery_control, spearmanr

from leaper.config import scene_config
from leaper.errors import ArtifactError
from leaper.scene import Scene

CLASSES = ("success", "left_the_disc", "near_miss", "stalled_far", "other")


BODY_NAMES = ("hand", "target", "cube2", "cube3")


def load(eval_json: Path) -> dict:
    try:
        d = json.loads(Path(eval_json).read_text())
        d["per_episode"], d["settings"]["goal_radius"]  # noqa: B018 (what every mode needs)
        return d
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as e:
        raise ArtifactError(f"cannot read {eval_json} as an evaluation ({type(e).__name__}: {e}); give eval.json files "
                            "written by `leaper eval` or `leaper train`") from None


def mode_of(e: dict, radius: float, near: float, far: float) -> str:
    if e["success"]:
        return "success"
    if e["min_distance"] < radius:
        return "left_the_disc"
    if e["final_distance"] < radius + near:
        return "near_miss"
    if e["min_distance"] >= far:
        return "stalled_far"
    return "other"


def failure_modes(eval_json: Path, near: float = 0.02, far: float = 0.2) -> dict:
    d = load(eval_json)
    radius = float(d["settings"]["goal_radius"])
    scene = Scene.from_config(scene_config(d["env"]))
    x0, x1, y0, y1 = scene.table
    edge = scene.cube_size / 2 + 0.01
    counts = dict.fromkeys(CLASSES, 0)
    at_edge = 0
    for e in d["per_episode"]:
        counts[mode_of(e, radius, near, far)] += 1
        x, y = e["final"][1][:2]
        if not e["success"] and min(x - x0, x1 - x, y - y0, y1 - y) < edge:
            at_edge += 1
    return {
        "eval": str(eval_json), "env": d["env"], "controller": d["controller"], "episodes": d["episodes"],
        "start": d["settings"]["start"], "randomise": d["settings"]["randomise"], "obs_noise": d["settings"]["obs_noise"],
        "success_rate": d["success_rate"], "modes": counts, "failures_at_table_edge": at_edge,
        "thresholds_m": {"goal_radius": radius, "near": near, "far": far},
    }


def features(e: dict, walls: int) -> dict[str, float]:
    """An episode's start coordinates and physics draws, by name."""
    out = {f"start.{b}.{c}": float(v) for b, pose in zip(BODY_NAMES, e["start"]) for c, v in zip("xy", pose[:2])}
    out.update({f"start.{b}.yaw": float(pose[2]) for b, pose in zip(BODY_NAMES, e["start"])})
    f = e["physics"]["friction"]
    names = ["table", "rim", *(f"wall{i}" for i in range(walls)), "hand", *BODY_NAMES[1:]]
    out.update({f"friction.{n}": float(v) for n, v in zip(names, f)})
    out.update({f"mass.{n}": float(v) for n, v in zip(BODY_NAMES[1:], e["physics"]["mass"])})
    return out


def associate(evals: list[Path], mode: str, near: float = 0.02, far: float = 0.2) -> dict:
    """How often each draw (start state and physics) ended in `mode`, against its features, over `evals`.

    Evaluations with the same seed share their draws (episode i's start and physics come from its own stream), so
    the unit is the draw, not the episode: per draw (seed, episode, randomised or not) the share of the evals in which it ended in
    `mode`, and per feature Spearman's rho between that share and the feature, with the Benjamini-Hochberg
    adjusted p-values over all features compared.
    """
    draws: dict[tuple[int, int], tuple[dict, list[bool]]] = {}
    for f in evals:
        d = load(f)
        walls = len(Scene.from_config(scene_config(d["env"])).walls)
        for e in d["per_episode"]:
            key = (int(d["seed"]), int(e["episode"]), bool(d["settings"]["randomise"]))  # nominal: the same starts, other physics
            feats, hits = draws.setdefault(key, (features(e, walls), []))
            hits.append(mode_of(e, float(d["settings"]["goal_radius"]), near, far) == mode)
    rows = [feats for feats, _ in draws.values()]
    share = np.array([np.mean(hits) for _, hits in draws.values()])
    if np.ptp(share) == 0:
        raise ArtifactError(f"--associate {mode}: every draw has the same share of {mode} episodes ({share[0]:g})")
    names = [k for k in rows[0] if np.ptp([r[k] for r in rows]) > 0]
    tests = [spearmanr(share, [r[k] for r in rows]) for k in names]
    q = false_discovery_control([t.pvalue for t in tests])
    out = [{"feature": k, "rho": float(t.statistic), "p": float(t.pvalue), "p_bh": float(qk)}
           for k, t, qk in zip(names, tests, q)]
    return {"evals": [str(f) for f in evals], "mode": mode, "draws": len(draws), "episodes": sum(len(h) for _, h in draws.values()),
            "draws_ever_in_mode": int((share > 0).sum()), "features": sorted(out, key=lambda r: r["p"])}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("evals", nargs="+", type=Path, help="eval.json files")
    p.add_argument("--near", type=float, default=0.02, help="metres outside the disc that still count as a near miss")
    p.add_argument("--far", type=float, default=0.2, help="closest approach (m) from which an episode counts as stalled far")
    p.add_argument("--associate", choices=CLASSES, help="compare this mode's episodes with the rest (pooled)")
    p.add_argument("--out", type=Path, help="write a JSON list here instead of printing")
    a = p.parse_args(argv)
    rows = [failure_modes(f, a.near, a.far) for f in a.evals]
    if a.associate:
        rows.append(associate(a.evals, a.associate, a.near, a.far))
    if a.out:
        a.out.write_text(json.dumps(rows, indent=1) + "\n")
    else:
        for r in rows:
            print(json.dumps(r))


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
