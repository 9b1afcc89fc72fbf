"""How well one segment of a plan executes in MuJoCo: the planner's 2-D pushing model against the learner's physics.

For each plan given, from each of its reset states i at rest (`Plan.reset_state_ids`) whose next state i + 1 is one
too, runs the paper's open-loop controller (`OpenLoopController`, the hand tracks the plan's hand states) for segment
i's control steps only, in the scene's nominal MuJoCo model without observation noise, and measures where the objects
end against knot i + 1: the target's centre and the largest error over the three cubes, in metres. Each segment starts
from the plan's own knot, so errors do not add up along the plan as they do open-loop (`leaper.planning.executable`,
whose docstring quotes this file's result).

    python benchmarks/segment_fidelity.py benchmarks/results/env3_s0/leaper/plan.npz ... \\
        --out benchmarks/results/segment_fidelity.json
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from leaper.config import scene_config
from leaper.control.controllers import OpenLoopController, knot_steps, plan_horizon
from leaper.envs.rearrangement import RearrangementEnv
from leaper.evaluation import evaluate
from leaper.io import json_text, write_json_atomic
from leaper.planning.executable import NUM_ENVS
from leaper.planning.plan import Plan
from leaper.scene import Scene


def segment_errors(scene: Scene, plan: Plan) -> list[dict]:
    """Per segment i -> i + 1 (both reset states): where one segment of open-loop pushing from knot i at rest leaves
    the target and the cubes, against knot i + 1 (metres; nominal physics, no observation noise)."""
    valid = set(plan.reset_state_ids(scene))
    segments = [i for i in sorted(valid) if i + 1 in valid]
    steps = knot_steps(plan, scene.control_dt)
    controller = OpenLoopController(scene, plan, horizon=plan_horizon(scene, plan))
    env = RearrangementEnv(scene, num_envs=min(NUM_ENVS, len(segments)), seed=0, randomise=False, obs_noise=False)
    out = []
    try:
        by_length: dict[int, list[int]] = {}
        for i in segments:
            by_length.setdefault(int(steps[i + 1] - steps[i]), []).append(i)
        for length, ids in sorted(by_length.items()):
            env.horizon = length
            for b in range(0, len(ids), env.num_envs):
                batch = ids[b : b + env.num_envs]
                r = evaluate(env, controller, len(batch), 0, starts=plan.states[batch], start_ids=batch)
                for e in r.per_episode:
                    i = e.start_index  # rows 1-3 of a C-state are the cubes, the target first (leaper.scene.BODIES)
                    err = np.linalg.norm(np.asarray(e.final)[1:, :2] - plan.states[i + 1][1:, :2], axis=1)
                    moved = np.linalg.norm(plan.states[i + 1][1:, :2] - plan.states[i][1:, :2], axis=1)
                    out.append({"segment": i, "steps": length, "target_error_m": round(float(err[0]), 4),
                                "max_cube_error_m": round(float(err.max()), 4),
                                "target_moved_m": round(float(moved[0]), 4), "fault": e.fault})
    finally:
        env.close()
    return sorted(out, key=lambda s: s["segment"])


def summary(segments: list[dict], key: str) -> dict:
    v = np.array([s[key] for s in segments])
    return {"median": round(float(np.median(v)), 4), "p90": round(float(np.quantile(v, 0.9)), 4),
            "max": round(float(v.max()), 4)}


def main() -> None:
    from leaper.cli.common import machine

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plans", nargs="+", type=Path, help="plan.npz files")
    ap.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    ap.add_argument("--commit", default="", help="the commit the code came from, recorded in the output")
    a = ap.parse_args()
    t0 = time.perf_counter()
    plans, groups = [], {}  # groups: "env contact" -> the segments of all its plans
    for path in a.plans:
        plan = Plan.load(path)
        scene = Scene.from_config(scene_config(plan.meta["env"]))
        segs = segment_errors(scene, plan)
        pushing = [s for s in segs if s["target_moved_m"] > 0.001]
        plans.append({"plan": str(path), "env": plan.meta["env"], "contact": plan.meta.get("contact"), "steps": len(plan),
                      "segments": len(segs), "target_error_m": summary(segs, "target_error_m"),
                      "max_cube_error_m": summary(segs, "max_cube_error_m"), "pushing_segments": len(pushing),
                      "target_error_m_pushing": summary(pushing, "target_error_m") if pushing else None,
                      "faults": sum(s["fault"] for s in segs),
                      "target_error_mm_by_segment": {s["segment"]: round(1000 * s["target_error_m"], 1) for s in segs}})
        groups.setdefault(f"{plans[-1]['env']} {plans[-1]['contact']}", []).append(segs)
    pooled = {k: sum(v, []) for k, v in groups.items()}
    result = {"what": "one plan segment executed open-loop from its knot at rest in nominal MuJoCo: the objects' error "
                      "against the next knot", "command": "python benchmarks/segment_fidelity.py "
                      + " ".join(str(p) for p in a.plans), "commit": a.commit, "machine": machine(),
              "by_env_and_contact": {k: {"plans": len(groups[k]), "segments": len(v),
                                         "target_error_m": summary(v, "target_error_m"),
                                         "max_cube_error_m": summary(v, "max_cube_error_m")}
                                     for k, v in pooled.items()},
              "plans": plans, "wall_s": round(time.perf_counter() - t0, 1)}
    print(json_text({k: v for k, v in result.items() if k != "plans"}
                    | {"plans": [{k: v for k, v in p.items() if k != "target_error_mm_by_segment"} for p in plans]}), end="")
    if a.out is not None:
        write_json_atomic(a.out, result)


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
