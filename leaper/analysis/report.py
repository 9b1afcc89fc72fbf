"""`leaper report`'s content: the paper's tables (Markdown) and what its figures show, from run folders.

`compose_report` returns the report's Markdown and the figures it links (`Figure`: a name and the
aggregates to draw); the command (`leaper.cli.report`) draws them with `leaper.viz.report_figures`
and writes the folder: `report.md`, `learning_curves.png/.svg`, `plan_frontier.png/.svg` (runs
with a plan), `episodes_to_80.png/.svg`.
"""

from __future__ import annotations

import re
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from leaper.analysis import aggregate as agg
from leaper.analysis.runs import Run, base_of, display_path, find_runs, natural_key, variant_of
from leaper.errors import ArtifactError
from leaper.stats import mean_ci

METHOD_ORDER = ["HER", "Weld LeaPER", "QS LeaPER", "Dynamic LeaPER"]
CONTROLLER_COLUMNS = [("open_loop", "Open-Loop"), ("ilqr", "iLQR"), ("policy", "LeaPER")]
PAPER_TABLE = {"env1": (0.00, 0.78, 1.00), "env2": (0.06, 0.08, 0.92), "env3": (0.02, 0.14, 0.99)}
# The paper's LeaPER results per env (its Figure and text): final success after 5000 episodes; its speed-up claims.
PAPER_LEAPER = {"env1": "1.00; 80 % within 1000", "env2": "0.92; 5x fewer episodes than HER", "env3": "0.99"}
HEADLINE_METHODS = ["HER", "QS LeaPER", "Weld LeaPER"]
CONTACT_SHORT = {"HER": "HER", "QS LeaPER": "QS", "Weld LeaPER": "Weld", "Dynamic LeaPER": "Dynamic"}


def order_key(method: str) -> tuple[int, str]:
    """Sort key of a method label: the paper's order, a variant with its method."""
    base = base_of(method)  # a variant ("QS LeaPER [agent.action_l2=0.05]") sorts with its method
    return (METHOD_ORDER.index(base) if base in METHOD_ORDER else len(METHOD_ORDER), method)


def _eval_start(run: Run) -> str:
    return str(run.config.get("eval", {}).get("start", "S"))  # runs older than eval.start started from S


def _fmt_eps(v: float) -> str:
    return f"{v:.0f}" if np.isfinite(v) else "not reached"


def _distinct(values) -> str:
    """The distinct values of one setting across runs, e.g. `5000` or `1500, 5000`."""
    vals = sorted({"—" if v is None else str(v) for v in values}, key=natural_key)  # seeds 2 before 10
    return ", ".join(vals)


def _minutes(runs: list[Run]) -> str:
    walls = [w for r in runs if (w := _wall(r)) is not None]
    return f"{np.median(walls) / 60:.1f} ({min(walls) / 60:.1f}-{max(walls) / 60:.1f})" if walls else "—"


def _wall(run: Run) -> float | None:
    """run.json's wall time; for a resumed train run (`.hydra/resume-<k>/`), whose run.json covers only
    the last attempt, the training's own clock of metrics.csv, which a checkpoint carries across resumes."""
    resumed = run.command == "train" and any((run.path / ".hydra").glob("resume-*"))
    rows = run.metrics() if resumed else []
    return float(rows[-1]["wall_s"]) if rows and "wall_s" in rows[-1] else run.wall_s


def _trained(run: Run):
    """Episodes a train run trained: its last evaluation row (a resume may have changed train.episodes)."""
    rows = run.metrics()
    return int(rows[-1]["episodes"]) if rows else run.config.get("train", {}).get("episodes")


def _machines(runs: list[Run]) -> str:
    """The machines the runs recorded in run.json (older runs did not record one)."""
    seen = sorted({f"{m.get('host', '?')} ({m.get('cpus', '?')} CPUs, {m.get('processor', '?')})"
                   for r in runs if isinstance(m := r.info.get("machine"), dict)})
    unknown = sum(1 for r in runs if not isinstance(r.info.get("machine"), dict))
    parts = seen + ([f"not recorded for {unknown} runs"] if unknown else [])
    return "; ".join(parts) if parts else "not recorded"


def _final_cell(runs: list[Run], name_seed: bool = False) -> str:
    """Final success of one method's runs: one seed gives its final evaluation with a 90 % Wilson interval
    over its episodes (`name_seed`: and says which seed); several seeds their mean with a 90 % Student-t
    interval over seeds."""
    if len(runs) == 1:
        (cell,) = agg.success_table(runs).values()  # its final eval.json's episodes, as the controllers' table pools them
        lo, hi = cell.ci90
        return f"{cell.rate:.2f} [{lo:.2f}, {hi:.2f}]" + (f" (seed {runs[0].seed})" if name_seed else "")
    mean, lo, hi = mean_ci(np.array([[agg.final_success(r)] for r in runs]))
    return f"{mean[0]:.2f} [{max(lo[0], 0):.2f}, {min(hi[0], 1):.2f}] (mean of {len(runs)} seeds)"


def _plan_steps(run: Run) -> str | None:
    """The steps of the plan a LeaPER run trained from (the plan.json it keeps; None for runs without one)."""
    try:
        return str(run.json("plan.json")["steps"])
    except (KeyError, OSError, ValueError):
        return None


def _short_keys(variant: str) -> str:
    """A variant's settings by the last part of each key: `reset.plan_sampling=frontier` -> `plan_sampling=frontier`."""
    return re.sub(r"(?<![\w.])(?:\w+\.)+(\w+=)", r"\1", variant)


def _variant_suffix(method: str) -> str:
    """` (plan_sampling=frontier)` for a variant's label, "" for a base method: how the tables name a variant's value."""
    v = variant_of(method)
    return f" ({_short_keys(v)})" if v else ""


def headline_lines(train: list[Run], threshold: float = 0.8) -> list[str]:
    """The README's results table: per env, final success and episodes to `threshold` of HER, QS LeaPER and
    Weld LeaPER, next to the paper's. A method's variants (runs of other settings, named by `label_variants`)
    get a value each, with their settings, so no value mixes settings."""
    to_x = {(r.env, r.method): r for r in agg.episodes_to_threshold(train, threshold)}
    short = " / ".join(CONTACT_SHORT.get(m, m) for m in HEADLINE_METHODS)
    lines = [f"| env | episodes | seeds | plan steps | " + " | ".join(HEADLINE_METHODS) +
             f" | episodes to {threshold:.0%}, median: {short} | paper (LeaPER) |",
             "|---|---|---|---|" + "---|" * len(HEADLINE_METHODS) + "---|---|"]
    for env in sorted({r.env for r in train}):
        runs = [r for r in train if r.env == env]
        several = len({r.seed for r in runs}) > 1
        cells, speed = [], []
        for base in HEADLINE_METHODS:
            finals, firsts = [], []
            for m in sorted({r.method for r in runs if base_of(r.method) == base}):
                v = _variant_suffix(m)
                finals.append(_final_cell([r for r in runs if r.method == m], several) + v)
                e = to_x[(env, m)]
                reached = f" ({e.reached} of {len(e.per_seed)} seeds reached)" if 0 < e.reached < len(e.per_seed) else ""
                firsts.append(_fmt_eps(e.percentile(50)) + reached + v)
            cells.append("; ".join(finals) or "not run")
            speed.append("; ".join(firsts) or "—")
        plans = sorted({f"{CONTACT_SHORT.get(base_of(r.method), '?')} {steps}" for r in runs
                        if not r.is_her and (steps := _plan_steps(r))}, key=natural_key)
        lines.append(f"| {env} | {_distinct(_trained(r) for r in runs)} | {_distinct(r.seed for r in runs)} | "
                     f"{', '.join(plans) or '—'} | " + " | ".join(cells) + f" | {' / '.join(speed)} | {PAPER_LEAPER.get(env, '—')} |")
    return lines


BLOCK_BEGIN = "<!-- leaper report headline"
BLOCK_END = "<!-- end leaper report headline -->"


def replace_headline_block(text: str, lines: list[str], command: str, where: str = "the file") -> str:
    """`text` with its headline block (between a line starting BLOCK_BEGIN and the line BLOCK_END) replaced
    by `lines`, under a begin marker naming `command`. A Markdown file keeps its results table generated
    from the runs this way (`leaper report ... --into README.md`) instead of copied by hand."""
    rows = text.splitlines(keepends=True)
    begins = [i for i, ln in enumerate(rows) if ln.startswith(BLOCK_BEGIN)]
    ends = [i for i, ln in enumerate(rows) if ln.strip() == BLOCK_END]
    if len(begins) != 1 or len(ends) != 1 or ends[0] < begins[0]:
        raise ArtifactError(f"{where} needs exactly one headline block: a line starting `{BLOCK_BEGIN}` and, below it, "
                            f"the line `{BLOCK_END}`; add them where the table goes")
    b, e = begins[0], ends[0]
    block = [f"{BLOCK_BEGIN}: made by `{command}`; edit the runs, not this table -->\n"] + [ln + "\n" for ln in lines]
    return "".join(rows[:b] + block + rows[e:])


def _final_outcomes(run: Run) -> tuple[list[bool], list] | None:
    """A train run's final evaluation, episode by episode: the successes and the draws they ran on (each episode's id,
    start state and physics draw). None when eval.json does not record them (runs older than its per-episode fields)."""
    per = run.json("eval.json").get("per_episode")
    if not per or any("start" not in e or "physics" not in e for e in per):
        return None
    return [bool(e["success"]) for e in per], [(e["episode"], e["start"], e["physics"]) for e in per]


def paired_lines(train: list[Run]) -> list[str]:
    """Each pair of methods (or settings) with the same env and learner seed whose final evaluations ran on the very
    same draws (equal start states and physics, as every final evaluation at its default seed does): both, only one,
    and the exact McNemar p (`leaper.stats.paired_comparison`). Paired, it tells two runs apart where their Wilson
    intervals overlap; pairs whose draws differ are left out, not compared as if paired."""
    from leaper.stats import paired_comparison

    groups: dict[tuple[str, Any], list[tuple[Run, list[bool], list]]] = {}
    for r in train:
        if (got := _final_outcomes(r)) is not None:
            groups.setdefault((r.env, r.seed), []).append((r, *got))
    rows = []
    for (env, seed), members in sorted(groups.items(), key=lambda kv: (kv[0][0], natural_key(str(kv[0][1])))):
        members.sort(key=lambda m: order_key(m[0].method))
        for i, (a, sa, da) in enumerate(members):
            for b, sb, db in members[i + 1:]:
                if a.method == b.method or da != db:
                    continue
                t = paired_comparison(sa, sb)
                rows.append(f"| {env} | {seed} | {a.method} | {b.method} | {len(sa)} | {sum(sa)} / {sum(sb)} | {t['both']} | "
                            f"{t['only_a']} / {t['only_b']} | {t['exact_mcnemar_p']:.2g} |")
    if not rows:
        return []
    return ["## Paired final evaluations", "",
            "Runs of one env and learner seed whose final evaluations ran on the same episodes (the same start states "
            "and physics draws): successes of each, how many succeed with both and with only one, and the exact McNemar p "
            "(the two-sided binomial test of the discordant episodes).", "",
            "| env | seed | A | B | episodes | successes A / B | both | only A / only B | exact McNemar p |",
            "|---|---|---|---|---|---|---|---|---|", *rows, ""]


def seed_pair_lines(rows: list[agg.EpisodesToSuccess], threshold: float) -> list[str]:
    """Each pair of methods of one env that share two or more learner seeds, compared seed by seed on episodes to the
    threshold (`leaper.stats.paired_seed_comparison`): which got there first in how many seeds, the exact sign test, and
    the median per-seed ratio. The paper's claim (LeaPER needs fewer episodes than HER) is a paired claim across seeds;
    the medians of the table above are not paired."""
    from collections import Counter

    from leaper.stats import paired_seed_comparison

    def by_seed(r: agg.EpisodesToSuccess) -> dict:  # a seed run twice in one cell, or unknown, has no one value to pair
        n = Counter(r.seeds)
        return {s: v for s, v in zip(r.seeds, r.per_seed) if n[s] == 1 and s != agg.UNKNOWN_SEED}

    out = []
    for env in sorted({r.env for r in rows}):
        cells = sorted((r for r in rows if r.env == env), key=lambda r: order_key(r.method))
        for i, a in enumerate(cells):
            for b in cells[i + 1:]:
                t = paired_seed_comparison(by_seed(a), by_seed(b))
                if len(t["seeds"]) < 2:
                    continue
                ratio = f"{t['median_ratio']:.2f}" if np.isfinite(t["median_ratio"]) else "-"
                out.append(f"| {env} | {a.method} | {b.method} | {', '.join(map(str, t['seeds']))} | {t['a_first']} / "
                           f"{t['b_first']} / {t['ties']} | {t['sign_test_p']:.2g} | {ratio} |")
    if not out:
        return []
    return [f"### Seed by seed: which method got to {threshold:.0%} first", "",
            "Methods of one env on the learner seeds both ran: in how many seeds A got there first, B did, or neither "
            "(a seed that never got there counts as the later; both never, a tie; a seed run twice in one method is left out); "
            "the exact sign test of the untied seeds "
            "(five seeds all one way give p = 0.0625); and the median, over seeds where both got there, of A's episodes "
            "over B's.", "",
            "| env | A | B | seeds | A first / B first / tie | exact sign-test p | median per-seed A / B |",
            "|---|---|---|---|---|---|---|", *out, ""]


def _learner(run: Run) -> str:
    """The critic's target and the observation: `1-step, 16-d` is the paper's learner (keys older runs lack are its values);
    a scene may set its own (Env 3: `5-step, 28-d`), so the settings table names it per env."""
    agent, env = run.config.get("agent", {}), run.config.get("env", {})
    return f"{agent.get('n_step', 1)}-step, {28 if env.get('obs_velocities') else 16}-d"


def settings_lines(train: list[Run], evals: list[Run]) -> list[str]:
    """What the aggregates are made of: budgets, schedules, evaluation protocol, seeds, wall times.

    A number in a report means little without them, and runs of one cell may differ (a sweep
    that overrode a budget), so every cell lists the distinct values of its runs.
    """
    lines: list[str] = []
    if train:
        lines += ["## Settings of the training runs", "",
                  "| env | method | seeds | episodes | alpha | learner | envs x updates per cycle | eval every / episodes | "
                  "final eval episodes | wall time per run, min (median, range) |", "|---|---|---|---|---|---|---|---|---|---|"]
        groups: dict[tuple[str, str], list[Run]] = {}
        for r in train:
            groups.setdefault((r.env, r.method), []).append(r)
        for (env, method), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], order_key(kv[0][1]))):
            t = [r.config.get("train", {}) for r in rs]
            schedule = _distinct(f"{c.get('num_envs')} x {c.get('updates_per_cycle')}" for c in t)
            evaluation = _distinct(f"{c.get('eval_every')} / {c.get('eval_episodes')}" for c in t)
            alpha = _distinct(r.config.get("reset", {}).get("alpha", "?") for r in rs)
            lines.append(f"| {env} | {method} | {_distinct(r.seed for r in rs)} | {_distinct(_trained(r) for r in rs)} | {alpha} | "
                         f"{_distinct(_learner(r) for r in rs)} | {schedule} | {evaluation} | "
                         f"{_distinct(c.get('final_eval_episodes') for c in t)} | {_minutes(rs)} |")
        lines.append("")
    if evals:
        lines += ["## Settings of the evaluation runs", "",
                  "| env | controller | runs | episodes | eval seed | randomised physics | obs. noise | action delay | wall time, min |",
                  "|---|---|---|---|---|---|---|---|---|"]
        groups = {}
        for r in evals:
            groups.setdefault((r.env, r.method), []).append(r)
        for (env, ctrl), rs in sorted(groups.items()):
            e = [r.config.get("eval", {}) for r in rs]
            used = [r.json("eval.json").get("settings", {}) for r in rs]  # as run: the saved config keeps ${...} unresolved
            lines.append(f"| {env} | {ctrl} | {len(rs)} | {_distinct(c.get('episodes') for c in e)} | {_distinct(r.seed for r in rs)} | "
                         f"{_distinct(u.get('randomise') for u in used)} | {_distinct(u.get('obs_noise') for u in used)} | "
                         f"{_distinct(u.get('action_delay') for u in used)} | {_minutes(rs)} |")
        lines.append("")
    return lines


@dataclass
class Figure:
    """One figure of the report: `kind` learning_curves (data: [agg.Curve]) or episodes_to_threshold
    (data: [agg.EpisodesToSuccess]), written as `name`.png and .svg; report.md links `name`.png."""

    name: str
    kind: str
    data: list
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def file(self) -> str:
        return f"{self.name}.png"


@dataclass
class Report:
    markdown: str
    figures: list[Figure]
    headline: list[str]  # the headline table's lines (empty without completed train runs)


def compose_report(paths: list[str | Path], threshold: float = 0.8, need_headline: bool = False, by_plan: bool = False) -> Report:
    """The report of the runs under `paths`; with `need_headline`, no completed train run is an error; with `by_plan`,
    LeaPER runs are grouped by the plan they trained from (`find_runs`)."""
    runs = find_runs(paths, by_plan)
    if not runs:
        raise ArtifactError(f"no run folders (with .hydra/config.yaml) under {', '.join(map(str, paths))}")
    train = [r for r in runs if r.ok and r.command == "train"]
    if need_headline and not train:
        raise ArtifactError(f"--into: no completed train runs under {', '.join(map(str, paths))}, so no headline table to write")
    headline = headline_lines(train, threshold) if train else []
    markdown, figures = _markdown(runs, threshold, paths, headline)
    return Report(markdown, figures, headline)


def _markdown(runs: list[Run], threshold: float, paths, headline: list[str]) -> tuple[str, list[Figure]]:
    """report.md's text and the figures it links."""
    figures: list[Figure] = []
    ok = [r for r in runs if r.ok]
    train = [r for r in ok if r.command == "train"]
    evals = [r for r in ok if r.command == "eval" and _eval_start(r) == "S"]
    # Episodes from plan states (eval.start=plan, a diagnostic) are not the paper's test from S.
    from_plan = [r for r in ok if r.command == "eval" and _eval_start(r) != "S"]
    plans = [r for r in ok if r.command == "plan"]
    lines = [
        "# LeaPER report",
        "",
        f"Made by `leaper report` on {time.strftime('%Y-%m-%d %H:%M')} from {', '.join(f'`{p}`' for p in paths)}; "
        f"runs made on: {_machines(runs)}. {len(runs)} runs found: "
        f"{len(train)} train, {len(evals)} eval, {len(plans)} plan complete; {len(runs) - len(ok)} incomplete.",
        "",
    ]
    if from_plan:
        lines += [f"Not in the tables: {len(from_plan)} eval runs with `eval.start=plan` (episodes from plan states, not S): "
                  f"{', '.join(f'`{display_path(r.path)}`' for r in from_plan)}.", ""]
    if train:
        lines += ["## Headline", "", "Final success: 100-episode final evaluation from S (one seed: 90 % Wilson interval; several: "
                  "mean and 90 % Student-t interval over seeds). `leaper report ... --into FILE` writes this table into FILE.", ""]
        lines += headline + [""]
    lines += settings_lines(train, evals)
    if train:
        figures.append(Figure("learning_curves", "learning_curves", agg.learning_curves(train)))
        lines += ["## Learning curves", "", f"![learning curves]({figures[-1].file})", "",
                  "Success rate of the deterministic policy from S (periodic evaluations in `metrics.csv`); "
                  "mean across seeds with a 90 % Student-t interval.", ""]
        frontier = agg.learning_curves(train, "plan_frontier_fraction")
        if frontier:
            figures.append(Figure("plan_frontier", "learning_curves", frontier, {"ylabel": "plan frontier / plan length (mean, 90 % CI)"}))
            lines += ["## Plan-state frontier", "", f"![plan frontier]({figures[-1].file})", "",
                      "`plan_frontier` of `metrics.csv` as a fraction of the plan's length: the earliest plan state from "
                      "which every later state's running training success is >= 0.5 (1 = none yet, 0 = the whole plan; "
                      "`leaper/learning/curriculum.py`). It moves towards 0 as competence grows back along the plan. "
                      "One failing segment holds it back however much is learned before it, so the last column counts "
                      "`plan_learned`, the states whose estimate is >= 0.5 wherever they lie (for runs that predate that column, "
                      "counted from `plan_states.csv`).", "",
                      "| env | method | seeds | at episodes | frontier / plan length | learned states / plan length |",
                      "|---|---|---|---|---|---|"]
            learned = {(c.env, c.method): c for c in agg.learning_curves(train, "plan_learned_fraction")}
            for c in sorted(frontier, key=lambda c: (c.env, order_key(c.method))):
                n = learned.get((c.env, c.method))
                share = f"{n.mean[-1]:.2f}" if n is not None and n.seeds == c.seeds and n.episodes[-1] == c.episodes[-1] else "-"
                lines.append(f"| {c.env} | {c.method} | {c.seeds} | {int(c.episodes[-1])} | {c.mean[-1]:.2f} | {share} |")
            lines.append("")
        rows = agg.episodes_to_threshold(train, threshold)
        figures.append(Figure(f"episodes_to_{int(threshold * 100)}", "episodes_to_threshold", rows, {"threshold": threshold}))
        lines += [f"## Episodes to {threshold:.0%} success", "", f"![episodes to {threshold:.0%}]({figures[-1].file})", "",
                  "| env | method | seeds | reached | median | 20th pct. | 80th pct. | per seed |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in sorted(rows, key=lambda r: (r.env, order_key(r.method))):
            lines.append(f"| {r.env} | {r.method} | {len(r.per_seed)} | {r.reached} | {_fmt_eps(r.percentile(50))} | "
                         f"{_fmt_eps(r.percentile(20))} | {_fmt_eps(r.percentile(80))} | {', '.join(f'{_fmt_eps(v)} (seed {sd})' for sd, v in zip(r.seeds, r.per_seed))} |")
        lines += [""] + seed_pair_lines(rows, threshold)
        lines += ["## Final success of training runs", "",
                  "| env | method | seeds | mean final success | IQM (rliable) | IQM 90 % CI (stratified bootstrap) |",
                  "|---|---|---|---|---|---|"]
        finals: dict[tuple[str, str], list[float]] = defaultdict(list)
        for r in train:
            finals[(r.env, r.method)].append(agg.final_success(r))
        try:
            iqm = agg.iqm_by_method(finals)
        except ModuleNotFoundError as e:  # rliable is the optional `analysis` extra: without it the table keeps the means
            if e.name != "rliable":  # rliable is there but broken (a dependency of its own is missing): say so
                raise
            iqm = None
        for (env, method), vals in sorted(finals.items(), key=lambda kv: (kv[0][0], order_key(kv[0][1]))):
            cells = "{:.2f} | [{:.2f}, {:.2f}]".format(*iqm[(env, method)]) if iqm is not None else "— | —"
            lines.append(f"| {env} | {method} | {len(vals)} | {np.mean(vals):.2f} | {cells} |")
        lines.append("")
        if iqm is None:
            lines += ["IQM columns: rliable is not installed; `pip install -c constraints.txt \".[analysis]\"` adds it.", ""]
        lines += paired_lines(train)
    if evals:
        cells = agg.success_table(evals)
        envs = sorted({e for e, _ in cells})
        lines += ["## Success rates of controllers (the paper's table)", "",
                  "Pooled over eval runs of one protocol (shards, eval seeds and checkpoints pool); a controller's runs of "
                  "other settings get a value each, named by those settings. 90 % Wilson interval; the paper's value in parentheses.", "",
                  "| env | " + " | ".join(name for _, name in CONTROLLER_COLUMNS) + " |",
                  "|---|" + "---|" * len(CONTROLLER_COLUMNS)]
        for env in envs:
            row = []
            for k, (key, _) in enumerate(CONTROLLER_COLUMNS):
                paper = PAPER_TABLE.get(env, (None,) * 3)[k]
                ref = f" (paper {paper:.2f})" if paper is not None else ""
                # The controller's evaluations of other settings (variants) each get their own value, with their settings.
                values = [f"{c.rate:.2f} [{c.ci90[0]:.2f}, {c.ci90[1]:.2f}], n={c.episodes}{_variant_suffix(m)}"
                          for (e, m), c in sorted(cells.items(), key=lambda kv: natural_key(kv[0][1])) if e == env and base_of(m) == key]
                row.append("; ".join(values) + ref if values else f"—{ref}")
            lines.append(f"| {env} | " + " | ".join(row) + " |")
        lines.append("")
    if plans:
        cells = agg.planning_table(plans)
        lines += ["## Planning time (PC-RRT)", "", "Trials that found no plan within `planner.time_limit` count as unsolved at the time limit.", "",
                  "| env | contact | trials | solved | median s | 80th pct. s | mean plan length |",
                  "|---|---|---|---|---|---|---|"]
        for (env, contact), c in sorted(cells.items()):
            length = f"{np.mean(c.lengths):.1f}" if c.lengths else "—"
            lines.append(f"| {env} | {contact} | {len(c.times)} | {np.mean(c.solved):.0%} | {c.median:.2f} | {c.p80:.2f} | {length} |")
        lines.append("")
    bad = [r for r in runs if not r.ok]
    if bad:
        lines += ["## Incomplete runs (not in the aggregates above)", "", "| run | command | problems |", "|---|---|---|"]
        lines += [f"| `{display_path(r.path)}` | {r.command} | {'; '.join(r.problems)} |" for r in bad]
        lines.append("")
    lines += ["## Runs", "", "Each run's command line is Hydra's record of it (`.hydra/overrides.yaml`, and each resume's).", "",
              "| run | env | method | seed | status | command line |", "|---|---|---|---|---|---|"]
    lines += [f"| `{display_path(r.path)}` | {r.env} | {r.method} | {r.seed} | {r.status} | `{r.command_line}` |" for r in runs]
    return "\n".join(lines) + "\n", figures
