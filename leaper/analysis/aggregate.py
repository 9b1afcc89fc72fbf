"""Statistics of the paper's figures and tables, computed from runs.

- Learning curves: per env and method, success rate vs training episodes; mean across seeds with
  a 90 % confidence band (Student-t on the seed mean, as the paper's shaded regions).
- Episodes to 80 % success: the first evaluation at or above the threshold; per env x method the
  median with 20th / 80th percentiles across seeds (the paper's bar figure). A seed that never
  got there counts as "not reached" (reported, and placed at +inf for the percentiles).
- Success table: env x controller, success rate of eval runs (pooled episodes, Wilson 90 % CI).
- Planning table: env x contact model, median and 80th-percentile planning time, share solved.
- Beyond the paper: rliable's IQM of final success across seeds with stratified-bootstrap CIs.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from leaper.analysis.runs import Run
from leaper.stats import mean_ci, wilson_interval


@dataclass
class Curve:
    env: str
    method: str
    episodes: np.ndarray  # [K] evaluation points shared by every seed
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    seeds: int


def learning_curves(train_runs: list[Run], key: str = "success_rate") -> list[Curve]:
    """Per env and method, `key` of metrics.csv vs episodes: success_rate, or `<column>_fraction` for a
    plan-state count (plan_frontier, plan_learned) as a fraction of the plan's length."""
    groups: dict[tuple[str, str], list[list[dict]]] = defaultdict(list)
    for run in train_runs:
        rows = run.metrics()
        column = key.removesuffix("_fraction")
        if rows and column != key:  # runs that predate the column have none and are left out
            rows = [{**r, key: r[column] / r["plan_states"]} for r in rows
                    if r.get("plan_states") and np.isfinite(r.get(column, np.nan))]
        if rows:
            groups[(run.env, run.method)].append(rows)
    curves = []
    for (env, method), seeds in sorted(groups.items()):
        # Seeds share evaluation points when they share train.eval_every; keep the common prefix.
        grid = sorted(set.intersection(*(set(r["episodes"] for r in rows) for rows in seeds)))
        if not grid:
            continue
        table = np.array([[{r["episodes"]: r[key] for r in rows}[e] for e in grid] for rows in seeds])
        mean, low, high = mean_ci(table)
        curves.append(Curve(env, method, np.array(grid), mean, low, high, len(seeds)))
    return curves


def episodes_to_success(rows: list[dict], threshold: float = 0.8) -> float:
    for r in rows:
        if r["success_rate"] >= threshold:
            return float(r["episodes"])
    return float("inf")


UNKNOWN_SEED = -1  # EpisodesToSuccess.seeds entry of a run whose config names no seed (it sorts first; never paired)


@dataclass
class EpisodesToSuccess:
    env: str
    method: str
    per_seed: list[float]  # in seed order; inf = never reached within the run's budget
    seeds: list = field(default_factory=list)  # the seed of each entry of per_seed
    budget: float = float("nan")  # the most episodes any of these runs trained (what "not reached" means)

    @property
    def reached(self) -> int:
        return int(np.isfinite(self.per_seed).sum())

    def percentile(self, q: float) -> float:
        return float(np.percentile(np.array(self.per_seed, dtype=float), q, method="inverted_cdf"))


def episodes_to_threshold(train_runs: list[Run], threshold: float = 0.8) -> list[EpisodesToSuccess]:
    groups: dict[tuple[str, str], list[tuple]] = defaultdict(list)
    for run in train_runs:
        rows = run.metrics()
        trained = max((r["episodes"] for r in rows), default=0.0)
        groups[(run.env, run.method)].append((run.seed if run.seed is not None else UNKNOWN_SEED, episodes_to_success(rows, threshold), trained))
    out = []
    for (env, method), v in sorted(groups.items()):
        v.sort(key=lambda sv: sv[0])
        out.append(EpisodesToSuccess(env, method, [e for _, e, _ in v], [sd for sd, _, _ in v], max(b for _, _, b in v)))
    return out


@dataclass
class SuccessCell:
    successes: int
    episodes: int
    runs: int

    @property
    def rate(self) -> float:
        return self.successes / self.episodes

    @property
    def ci90(self) -> tuple[float, float]:
        return wilson_interval(self.successes, self.episodes, 0.90)


def success_table(eval_runs: list[Run]) -> dict[tuple[str, str], SuccessCell]:
    cells: dict[tuple[str, str], SuccessCell] = {}
    for run in eval_runs:
        e = run.json("eval.json")
        n = int(e["episodes"])
        k = int(round(float(e["success_rate"]) * n))
        # An eval run's method is its controller and its variant (label_variants): evaluations of other settings never pool.
        key = (str(e.get("env", run.env)), run.method if run.command == "eval" else str(e.get("controller", run.method)))
        c = cells.setdefault(key, SuccessCell(0, 0, 0))
        c.successes, c.episodes, c.runs = c.successes + k, c.episodes + n, c.runs + 1
    return cells


@dataclass
class PlanningCell:
    times: list[float]
    solved: list[bool]
    lengths: list[int]

    @property
    def median(self) -> float:
        return float(np.median(self.times))

    @property
    def p80(self) -> float:
        return float(np.percentile(self.times, 80))


def planning_table(plan_runs: list[Run]) -> dict[tuple[str, str], PlanningCell]:
    cells: dict[tuple[str, str], PlanningCell] = {}
    for run in plan_runs:
        if run.unsolved_plan:  # counted as unsolved at the time limit (a censored time), never dropped
            planner = run.config.get("planner", {})
            c = cells.setdefault((run.env, str(planner.get("contact", "?"))), PlanningCell([], [], []))
            c.times.append(float(planner.get("time_limit", float("nan"))))
            c.solved.append(False)
            continue
        p = run.json("plan.json")
        c = cells.setdefault((str(p.get("env", run.env)), str(p.get("contact", run.method))), PlanningCell([], [], []))
        c.times.append(float(p["planning_time_s"]))
        c.solved.append(bool(p.get("solved", True)))
        c.lengths.append(int(p.get("length", p.get("steps", 0)) or 0))
    return cells


def final_success(run: Run) -> float:
    """A train run's final success: its final evaluation (eval.json)."""
    return float(run.json("eval.json")["success_rate"])


def iqm_by_method(finals: dict[tuple[str, str], list[float]], reps: int = 2000, seed: int = 0) -> dict[tuple[str, str], tuple[float, float, float]]:
    """rliable IQM of each (env, method)'s final successes across seeds (`final_success` per run), with a 90 %
    stratified-bootstrap interval. Raises ModuleNotFoundError when rliable (the optional `analysis` extra) is missing."""
    from rliable import library as rly
    from rliable import metrics

    out = {}
    np.random.seed(seed)  # rliable draws its bootstrap from numpy's global RNG
    for key, vals in sorted(finals.items()):
        scores = {key[1]: np.asarray(vals, dtype=float)[:, None]}
        point, interval = rly.get_interval_estimates(
            scores, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=reps, confidence_interval_size=0.90
        )
        out[key] = (float(point[key[1]][0]), float(interval[key[1]][0, 0]), float(interval[key[1]][1, 0]))
    return out
