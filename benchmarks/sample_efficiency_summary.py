"""Summary table and figure of every sample-efficiency result in benchmarks/results/.

Reads the JSON files written by `benchmarks/sample_efficiency.py` (one or many runs per file) in
--results, prints a JSON summary (episodes to the threshold per alpha and seed; runs that did not get
there within their budget are listed with their budget), and draws the periodic-evaluation curves.
Runs are grouped by alpha *and* by their recorded learning settings (action L2, schedule): runs of
different settings are never pooled. Files from before the settings were recorded are kept in
results/action_l2_1.0/ (they ran with the then-default agent.action_l2=1.0).

    python benchmarks/sample_efficiency_summary.py [--env env1] [--figure docs/figures/sample_efficiency_env1.png]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

RESULTS = Path(__file__).parent / "results"


def settings_label(run: dict) -> str:
    settings = run.get("settings")
    return ", ".join(f"{k}={v}" for k, v in sorted(settings.items())) if settings else "settings not recorded"


def load_runs(env: str, results: Path = RESULTS) -> list[dict]:
    runs = []
    for path in sorted(results.glob("*.json")):
        data = json.loads(path.read_text())
        if data.get("benchmark") == "sample_efficiency" and data.get("env") == env:
            runs += [{**r, "file": path.name, "threshold": data["threshold"], "max_episodes": data["max_episodes"]} for r in data["runs"]]
    return runs


def summarise(runs: list[dict]) -> dict[str, dict]:
    """Episodes to the threshold per seed, one entry per (alpha, learning settings)."""
    summary: dict[str, dict] = {}
    for r in sorted(runs, key=lambda r: (settings_label(r), r["alpha"], r["seed"])):
        s = summary.setdefault(f"alpha={r['alpha']} [{settings_label(r)}]", {"seeds": [], "episodes_to_threshold": [], "trained_episodes": [], "wall_s": []})
        s["seeds"].append(r["seed"])
        s["episodes_to_threshold"].append(r["episodes_to_threshold"])
        s["trained_episodes"].append(r["trained_episodes"])
        s["wall_s"].append(r["wall_s"])
    return summary


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--env", default="env1")
    ap.add_argument("--results", type=Path, default=RESULTS, help="folder of sample_efficiency JSON files")
    ap.add_argument("--figure", type=Path, default=None)
    args = ap.parse_args()
    runs = load_runs(args.env, args.results)
    print(json.dumps({"env": args.env, "runs": len(runs), "summary": summarise(runs)}, indent=1))
    if args.figure and runs:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 3.6))
        for r in runs:
            e, s = zip(*r["curve"])
            label = "LeaPER (alpha 0.5)" if r["alpha"] > 0 else "HER (alpha 0)"
            ax.plot(e, s, color="C2" if r["alpha"] > 0 else "C0", ls=("-", "--", ":", "-.")[r["seed"] % 4], alpha=0.85,
                    label=f"{label}, seed {r['seed']}")
        ax.axhline(runs[0]["threshold"], color="k", lw=0.8, ls=":")
        ax.set_xlabel("training episodes")
        ax.set_ylabel("success rate (20 eval episodes)")
        labels = sorted({settings_label(r) for r in runs})
        ax.set_title(f"{args.env}: evaluation from S, randomised physics\n{'; '.join(labels)}", fontsize=8)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        args.figure.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.figure, dpi=120, bbox_inches="tight")
        fig.savefig(args.figure.with_suffix(".svg"), bbox_inches="tight")


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
