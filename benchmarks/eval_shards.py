"""Pool the eval.json shards of one evaluation (`leaper eval eval.first_episode=...`) into one result (prints JSON).

  .venv/bin/python benchmarks/eval_shards.py RUN_OR_EVAL_JSON [...] [--commit SHA] [--command "..."]
      [--machine "..."] [--note "..."] [--out benchmarks/results/ilqr_receding_env1_window61_100.json]

Episode i of an evaluation depends only on (eval seed, i), so shards of one controller, env, seed and
settings are one evaluation when their episode ids do not overlap. This checks that (it refuses shards
of different settings, and keeps the first shard's copy of an episode run twice only if both copies
agree: a reproduction check), then recomputes the success rate, its 90 % Wilson interval, the mean final
distance and, for iLQR, the solve statistics over every window solve of every shard.

`--paired EVAL ...` compares the pooled evaluation with other evaluations of the same episodes (same env, eval
seed and episode ids: an Open-Loop run, a policy's final evaluation): per episode, which succeed with both or only
one, and the exact McNemar p (`leaper.stats.paired_comparison`), with the other's per-episode outcomes kept so the
test can be redone from the JSON alone.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from leaper.control.controllers import window_solves_summary
from leaper.stats import paired_comparison, wilson_interval

# Settings that differ between shards of one evaluation by construction (or that describe a run, not the test).
PER_SHARD = ("first_episode", "controller_info", "controller_setup_s")


def load(path: str) -> dict:
    p = Path(path)
    return json.loads((p / "eval.json" if p.is_dir() else p).read_text())


def _comparable(settings: dict, controller: str) -> dict:
    """A shard's settings less what differs between shards of one evaluation; a plan is compared by what it is
    (env, contact, seed, steps, goal distance), not by the path it was read from (a copy is the same plan).
    The batch size counts only for a policy, whose batched float32 forward pass rounds by batch size (EvalConfig.num_envs);
    open-loop and iLQR compute each env's action on its own in float64 (Env 1 iLQR: batch 12 and 20 bitwise equal), and
    `leaper eval` runs a last shard of fewer episodes than num_envs as a smaller batch."""
    out = {k: v for k, v in settings.items() if k not in PER_SHARD and not (k == "num_envs" and controller != "policy")}
    if isinstance(out.get("plan"), dict):
        out["plan"] = {k: v for k, v in out["plan"].items() if k != "path"}
    return out


def pool(shards: list[dict]) -> dict:
    """One evaluation from its shards; ValueError when they are not shards of one evaluation."""
    first = shards[0]
    same = {k: first[k] for k in ("controller", "env", "seed")}
    settings = _comparable(first["settings"], first["controller"])
    episodes: dict[int, dict] = {}
    repeated = []
    for s in shards:
        if {k: s[k] for k in same} != same:
            raise ValueError(f"not one evaluation: {({k: s[k] for k in same})} vs {same}")
        other = _comparable(s["settings"], s["controller"])
        if other != settings:
            diff = sorted(k for k in set(other) | set(settings) if other.get(k) != settings.get(k))
            raise ValueError(f"not one evaluation: settings differ in {', '.join(diff)}")
        for e in s["per_episode"]:
            i = int(e["episode"])
            if i in episodes:
                a, b = episodes[i], e
                if (a["success"], round(a["final_distance"], 9)) != (b["success"], round(b["final_distance"], 9)):
                    raise ValueError(f"episode {i} was run twice with different outcomes: the shards are not one evaluation")
                repeated.append(i)
                continue
            episodes[i] = e
    ids = sorted(episodes)
    rows = [episodes[i] for i in ids]
    n, ok = len(rows), sum(bool(e["success"]) for e in rows)
    low, high = wilson_interval(ok, n, 0.90)
    out = {**same, "episodes": n, "episode_ids": _ranges(ids), "successes": ok, "success_rate": ok / n,
           "ci90_low": low, "ci90_high": high, "mean_final_distance": float(np.mean([e["final_distance"] for e in rows])),
           "faults": sum(bool(e["fault"]) for e in rows), "shards": len(shards), "repeated_episodes_agree": sorted(set(repeated)),
           "wall_s": sum(float(s["wall_s"]) for s in shards), "settings": settings}
    infos = [s["settings"].get("controller_info") for s in shards]
    solves = [w for i in infos if i and "windows" in i for w in i["windows"].get("per_solve", [])]
    if solves:
        act = sum(i["act_seconds_per_episode"] * len(s["per_episode"]) for i, s in zip(infos, shards))
        out["window_solves"] = {**window_solves_summary(solves),
                                "act_seconds_per_episode": act / sum(len(s["per_episode"]) for s in shards)}
        out["plan_solve"] = {k: v for k, v in infos[0].items() if k != "windows"}
    out["per_episode"] = [{k: e[k] for k in ("episode", "success", "final_distance")} for e in rows]
    return out


def paired(pooled: dict, other: dict, source: str) -> dict:
    """`pooled` against another evaluation `other` of the same episodes; ValueError when they are not the same episodes."""
    for k in ("env", "seed"):
        if other.get(k) != pooled[k]:
            raise ValueError(f"{source} is not an evaluation of the same episodes: {k} {other.get(k)!r} vs {pooled[k]!r}")
    mine = {int(e["episode"]): bool(e["success"]) for e in pooled["per_episode"]}
    theirs = {int(e["episode"]): bool(e["success"]) for e in other["per_episode"]}
    if set(mine) != set(theirs):
        raise ValueError(f"{source} is not an evaluation of the same episodes: episode ids {_ranges(sorted(theirs))} vs "
                         f"{_ranges(sorted(mine))}")
    ids = sorted(mine)
    test = paired_comparison([mine[i] for i in ids], [theirs[i] for i in ids])
    successes = sum(theirs.values())
    return {"source": source, "controller": other.get("controller"), "episodes": len(ids), "successes": successes,
            "success_rate": successes / len(ids), "both": test["both"], "only_this": test["only_a"],
            "only_other": test["only_b"], "neither": test["neither"], "exact_mcnemar_p": test["exact_mcnemar_p"],
            "per_episode_success": [theirs[i] for i in ids]}


def _ranges(ids: list[int]) -> str:
    """[0, 1, 2, 5] -> '0-2, 5'."""
    parts, start = [], None
    for k, i in enumerate(ids):
        if start is None:
            start = i
        if k + 1 == len(ids) or ids[k + 1] != i + 1:
            parts.append(f"{start}-{i}" if i > start else f"{i}")
            start = None
    return ", ".join(parts)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("shards", nargs="+", help="eval.json files or leaper eval run folders")
    ap.add_argument("--commit", default=None)
    ap.add_argument("--command", default=None)
    ap.add_argument("--machine", default=None)
    ap.add_argument("--note", default=None, help="the protocol, in words")
    ap.add_argument("--out", default=None, help="also write the JSON here")
    ap.add_argument("--paired", nargs="*", default=[], help="eval.json files or run folders of other controllers on the same episodes")
    a = ap.parse_args()
    try:
        res = pool([load(s) for s in a.shards])
        pairs = [paired(res, load(p), p) for p in a.paired]
    except (OSError, json.JSONDecodeError) as e:
        sys.exit(f"eval_shards: cannot read a shard or --paired evaluation ({e}); give eval.json files or leaper eval run folders")
    except KeyError as e:
        sys.exit(f"eval_shards: a shard lacks {e}: is it a leaper eval eval.json?")
    except ValueError as e:
        sys.exit(f"eval_shards: {e}")
    res = {"benchmark": "eval_shards", "commit": a.commit, "machine": a.machine, "command": a.command, "protocol": a.note,
           "sources": a.shards, **res}
    if pairs:
        res["paired"] = pairs
    text = json.dumps(res, indent=1)
    if a.out:
        Path(a.out).write_text(text + "\n")
    print(json.dumps({k: v for k, v in res.items() if k not in ("per_episode", "settings", "plan_solve", "paired")}, indent=1))
    for q in pairs:
        print(json.dumps({k: v for k, v in q.items() if k != "per_episode_success"}))


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
