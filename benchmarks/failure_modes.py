"""How the episodes of an evaluation failed: where the policy's misses from S are.

For each `eval.json` given (`leaper eval` or a training run's final evaluation, from commit bd24ce0 on: it keeps
every episode's closest and final goal distance, final state and physics), counts the episodes by how they ended:

- `fault`: the simulation faulted (MuJoCo's warnings; such an episode counts as a failure in the success rate);
- `success`: the target ends in the goal disc;
- `left_the_disc`: it entered the disc during the episode and ends outside it (pushed through or out again);
- `near_miss`: it never entered, and ends within `--near` (2 cm) of the disc's edge;
- `stalled_far`: it never came within `--far` (0.2 m) of the goal (on Env 3 mostly the target held below the wall,
  from where the goal is at least 0.31 m away; `stalled_far_final_target` lists where each ended);
- `other`: the rest (it came nearer than `--far` and ended further than `--near` outside the disc).

`at_table_edge` counts, among the failures, those whose target ends within 1 cm of a table edge plus half
a cube (against MuJoCo's rim). One JSON object per file on stdout, or a JSON list with `--out`.

`--associate MODE` asks which start coordinates and physics draws the episodes of MODE share: per draw (an
evaluation seed's episode: evaluations of one seed share their draws) the share of the files in which it ended
in MODE, and per feature Spearman's rho against that share, with Benjamini-Hochberg adjusted p-values over the
features compared (scipy's `spearmanr`, `false_discovery_control`), and the share in each quarter of the draws by
that feature (`share_by_quarter`, lowest values first; `quarter_edges`: the feature where the quarters meet):

    python benchmarks/failure_modes.py benchmarks/results/env3_plan_winner_2f5900f/s{0,2}/eval.json --associate stalled_far
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.stats import false_discovery_control, spearmanr

from leaper.config import scene_config
from leaper.envs.mjcf import build_model
from leaper.envs.rearrangement import PhysicsRandomiser
from leaper.errors import ArtifactError, ConfigError
from leaper.scene import BODIES, Scene

CLASSES = ("fault", "success", "left_the_disc", "near_miss", "stalled_far", "other")
NEAR, FAR = 0.02, 0.2  # metres: a near miss ends within NEAR of the disc; a stall never comes within FAR of the goal
EPISODE_KEYS = ("episode", "success", "fault", "final_distance", "min_distance", "start", "final", "physics")


def load(eval_json: Path) -> dict:
    """An eval.json with every per-episode field the modes and features need; an ArtifactError naming what lacks."""
    try:
        d = json.loads(Path(eval_json).read_text())
        for key in ("env", "seed", "episodes", "controller"):
            d[key]  # noqa: B018
        d["settings"]["goal_radius"], d["settings"]["randomise"]  # noqa: B018
        missing = sorted({k for e in d["per_episode"] for k in EPISODE_KEYS if k not in e})
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as e:
        raise ArtifactError(f"cannot read {eval_json} as an evaluation ({type(e).__name__}: {e}); give eval.json files "
                            "written by `leaper eval` or `leaper train`") from None
    if missing:
        raise ArtifactError(f"{eval_json}: its episodes lack {', '.join(missing)} (evaluations before commit bd24ce0 did "
                            "not record them); evaluate the policy again with `leaper eval`")
    return d


def mode_of(e: dict, radius: float, near: float = NEAR, far: float = FAR) -> str:
    if e["fault"]:
        return "fault"
    if e["success"]:
        return "success"
    if e["min_distance"] < radius:
        return "left_the_disc"
    if e["final_distance"] < radius + near:
        return "near_miss"
    if e["min_distance"] >= far:
        return "stalled_far"
    return "other"


def failure_modes(eval_json: Path, near: float = NEAR, far: float = FAR) -> dict:
    d = load(eval_json)
    radius = float(d["settings"]["goal_radius"])
    scene = Scene.from_config(scene_config(d["env"]))
    x0, x1, y0, y1 = scene.table
    edge = scene.cube_size / 2 + 0.01
    counts = dict.fromkeys(CLASSES, 0)
    at_edge, stalled = 0, []
    for e in d["per_episode"]:
        mode = mode_of(e, radius, near, far)
        counts[mode] += 1
        x, y = e["final"][1][:2]
        if mode == "stalled_far":
            stalled.append([round(x, 3), round(y, 3)])
        if mode != "success" and min(x - x0, x1 - x, y - y0, y1 - y) < edge:
            at_edge += 1
    return {
        "eval": str(eval_json), "env": d["env"], "controller": d["controller"], "episodes": d["episodes"],
        "start": d["settings"]["start"], "randomise": d["settings"]["randomise"], "obs_noise": d["settings"]["obs_noise"],
        "success_rate": d["success_rate"], "modes": counts, "failures_at_table_edge": at_edge,
        "stalled_far_final_target": stalled, "thresholds_m": {"goal_radius": radius, "near": near, "far": far},
    }


def features(e: dict, friction_names: list[str]) -> dict[str, float]:
    """An episode's start coordinates and physics draws, by name (`PhysicsRandomiser.friction_names`: the entity of each
    friction draw; masses are the cubes')."""
    out = {f"start.{b}.{c}": float(v) for b, pose in zip(BODIES, e["start"]) for c, v in zip("xy", pose[:2])}
    out.update({f"start.{b}.yaw": float(pose[2]) for b, pose in zip(BODIES, e["start"])})
    out.update({f"friction.{n}": float(v) for n, v in zip(friction_names, e["physics"]["friction"])})
    out.update({f"mass.{n}": float(v) for n, v in zip(BODIES[1:], e["physics"]["mass"])})
    return out


def share_by_quarter(share: np.ndarray, feature: np.ndarray) -> dict:
    """The draws in four quarters by a feature's value, lowest first (ties by draw order): each quarter's mean share of
    the mode, and the feature's values where the quarters meet. What rho's sign and size mean in the mode's own units."""
    quarters = np.array_split(np.argsort(feature, kind="stable"), 4)
    return {"share_by_quarter": [round(float(share[i].mean()), 3) for i in quarters],
            "quarter_edges": [round(float(feature[i[-1]]), 4) for i in quarters[:-1]]}


def associate(evals: list[Path], mode: str, near: float = NEAR, far: float = FAR) -> dict:
    """How often each draw (start state and physics) ended in `mode`, against its features, over `evals`.

    Evaluations with the same seed share their draws (episode i's start and physics come from its own stream), so
    the unit is the draw, not the episode: per draw (seed, episode, randomised or not) the share of the evals in which
    it ended in `mode`, and per feature Spearman's rho between that share and the feature, with the Benjamini-Hochberg
    adjusted p-values over all features compared. When every draw is in every evaluation, also how many draws were in
    `mode` in k of them, beside the counts expected if each evaluation were in `mode` independently of the draw.
    """
    loaded = [load(f) for f in evals]
    envs = sorted({d["env"] for d in loaded})
    if len(envs) > 1:
        raise ConfigError(f"--associate: the evaluations are of different envs ({', '.join(envs)}); give one env's")
    scene = Scene.from_config(scene_config(envs[0]))
    friction_names = PhysicsRandomiser(scene, build_model(scene)).friction_names
    draws: dict[tuple[int, int, bool], tuple[dict, list[bool]]] = {}
    for d in loaded:
        for e in d["per_episode"]:
            key = (int(d["seed"]), int(e["episode"]), bool(d["settings"]["randomise"]))  # nominal: the same starts, other physics
            feats, hits = draws.setdefault(key, (features(e, friction_names), []))
            hits.append(mode_of(e, float(d["settings"]["goal_radius"]), near, far) == mode)
    rows = [feats for feats, _ in draws.values()]
    share = np.array([np.mean(hits) for _, hits in draws.values()])
    if np.ptp(share) == 0:
        raise ArtifactError(f"--associate {mode}: every draw has the same share of {mode} episodes ({share[0]:g})")
    names = [k for k in rows[0] if np.ptp([r[k] for r in rows]) > 0]
    tests = [spearmanr(share, [r[k] for r in rows]) for k in names]
    q = false_discovery_control([t.pvalue for t in tests])
    out = [{"feature": k, "rho": float(t.statistic), "p": float(t.pvalue), "p_bh": float(qk),
            **share_by_quarter(share, np.array([r[k] for r in rows]))} for k, t, qk in zip(names, tests, q)]
    result = {"evals": [str(f) for f in evals], "mode": mode, "draws": len(draws), "episodes": sum(len(h) for _, h in draws.values()),
              "draws_ever_in_mode": int((share > 0).sum()), "features": sorted(out, key=lambda r: r["p"])}
    n = len(evals)
    if all(len(h) == n for _, h in draws.values()):
        hits = np.array([h for _, h in draws.values()])  # [draws, evals]
        rate = hits.mean(axis=0)
        expected = np.array([1.0])  # Poisson-binomial: k of the n evaluations in mode, each at its own rate
        for r in rate:
            expected = np.convolve(expected, [1 - r, r])
        result["draws_by_evals_in_mode"] = np.bincount(hits.sum(axis=1), minlength=n + 1).tolist()
        result["expected_if_independent"] = [round(float(x), 2) for x in len(draws) * expected]
    return result


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("evals", nargs="+", type=Path, help="eval.json files")
    p.add_argument("--near", type=float, default=NEAR, help="metres outside the disc that still count as a near miss")
    p.add_argument("--far", type=float, default=FAR, help="closest approach (m) from which an episode counts as stalled far")
    p.add_argument("--associate", choices=CLASSES, help="which draws this mode shares: per draw its share of the evaluations")
    p.add_argument("--out", type=Path, help="write a JSON list here instead of printing")
    a = p.parse_args(argv)
    if not 0 <= a.near < a.far:
        raise ConfigError(f"--near {a.near:g} --far {a.far:g}: need 0 <= near < far (metres)")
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
