"""PC-RRT for a Scene: search in a child process, then expand and check the plan by replay.

`plan_scene(scene, planner_cfg, seed)` returns a `Plan` with one control per control step of
env.control_dt (a control OMPL held for k steps becomes k equal controls), with the states after
every step: the learner resets to any of them. Before it is returned, the plan is replayed in the
pymunk model from x_I; its knot states must agree with OMPL's (<= 1 mm; they agree bit for bit,
as the model is a pure function of state and control), every state must be valid for the Scene
and the last one in the goal disc. At the end, every body is at rest: the C-state has no
velocities, and the quasi-static model zeroes them at the end of each control step.
"""

from __future__ import annotations

import hashlib
import json
import pickle
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np

from leaper.errors import PlanningFailed
from leaper.planning.config import PlannerConfig
from leaper.planning.physics import PushingModel
from leaper.planning.plan import Plan
from leaper.planning.progress import GeodesicField, progress_steps
from leaper.planning.rollout import rollout
from leaper.planning.shortcut import shortcut
from leaper.scene import Scene

REPLAY_TOL = 1e-3  # metres: a plan whose replay from x_I strays further than this from OMPL's knots is refused
Progress = Callable[[dict], None]


@dataclass
class PlannerStats:
    solved: bool
    planning_time_s: float  # OMPL's solve() time, in the child process
    wall_s: float  # including the child process's start (~0.4 s)
    cpu_s: float  # CPU time of the search (robust to other load on the machine)
    propagations: int
    simulated: int  # propagations that needed the pymunk engine
    tree_size: int
    best_goal_distance_m: float
    algorithm: str
    contact: str
    seed: int
    tree_edges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 12)), repr=False)
    search_seed: int = 0  # the seed of the search whose plan was kept (= seed when planner.attempts = 1)
    attempt_steps: list = field(default_factory=list)  # steps of each attempt's plan, None if unsolved
    attempt_progress_steps: list = field(default_factory=list)  # leaper.planning.progress.progress_steps of each, None if unsolved
    attempt_executable: list = field(default_factory=list)  # planner.select=executable: executable_fraction of each, None if unsolved


def attempt_seeds(seed: int, attempts: int) -> list[int]:
    """OMPL seeds of planner.attempts searches: the first is `seed` itself, so attempts=1 is the
    plain search; the others come from numpy's SeedSequence([seed, i]), < 2**31 for OMPL."""
    return [int(seed)] + [int(np.random.SeedSequence([int(seed), i]).generate_state(1)[0] >> 1) for i in range(1, attempts)]


def plan_scene(
    scene: Scene, planner_cfg: PlannerConfig, seed: int, progress: Progress | None = None, tree_max: int = 0
) -> tuple[Plan, PlannerStats]:
    """Plan from the scene's x_I to its goal; raise `PlanningFailed` if the time limit passes first.

    `progress(dict)` is called about every `planner.progress_period` seconds with elapsed_s,
    tree_size, best_goal_distance_m, propagations. `tree_max` > 0 also returns up to that many
    search-tree edges in the stats (for plan.rrd).
    """
    cfg = planner_cfg.validate()
    start_problem = PushingModel.start_problem(scene, cfg)
    if start_problem is not None:
        raise PlanningFailed(start_problem)
    t0 = time.perf_counter()
    # planner.attempts: RRT's first solution is one random path, and its length varies a lot with the
    # seed (Env 2, seeds 0-2: 237, 53, 104 steps); with attempts > 1 the plan planner.select prefers
    # is kept. Times and propagations below are totals over the attempts: the cost of this plan.
    results = [(s, _search_in_child(scene, cfg, s, progress, tree_max)) for s in attempt_seeds(seed, cfg.attempts)]
    plans = [expand(scene, cfg, r) if r.solved else None for _, r in results]  # shortcut, when on, before comparing
    attempt_steps = [len(p) if p is not None else None for p in plans]
    geodesic = GeodesicField.of(scene)
    attempt_progress = [progress_steps(geodesic, p.states, cfg.progress_fraction) if p is not None else None for p in plans]
    attempt_executable: list = []
    if cfg.select == "executable":  # MuJoCo episodes: only when asked for
        from leaper.planning.executable import executable_fraction

        attempt_executable = [executable_fraction(scene, p) if p is not None else None for p in plans]
    rank = {"steps": attempt_steps, "progress": attempt_progress,
            "executable": [-f if f is not None else None for f in attempt_executable]}[cfg.select]
    solved = [k for k, n in enumerate(attempt_steps) if n is not None]  # min() keeps the first of equals
    chosen = (min(solved, key=lambda k: (rank[k], attempt_steps[k])) if solved
              else min(range(len(results)), key=lambda k: results[k][1].best_goal_distance_m))
    search_seed, result = results[chosen]
    stats = PlannerStats(
        solved=result.solved,
        planning_time_s=sum(r.planning_time_s for _, r in results),
        wall_s=time.perf_counter() - t0,
        cpu_s=sum(r.cpu_s for _, r in results),
        propagations=sum(r.propagations for _, r in results),
        simulated=sum(r.simulated for _, r in results),
        tree_size=result.tree_size,
        best_goal_distance_m=result.best_goal_distance_m,
        algorithm=cfg.algorithm,
        contact=cfg.contact,
        seed=int(seed),
        tree_edges=result.tree_edges,
        search_seed=int(search_seed),
        attempt_steps=attempt_steps,
        attempt_progress_steps=attempt_progress,
        attempt_executable=attempt_executable,
    )
    if not result.solved:
        tries = f"{cfg.attempts} searches of " if cfg.attempts > 1 else ""
        raise PlanningFailed(
            f"no plan for {scene.name} ({cfg.contact}, {cfg.algorithm}, seed {seed}) within {tries}planner.time_limit="
            f"{cfg.time_limit:g} s: best goal distance {result.best_goal_distance_m:.3f} m "
            f"(needs <= {cfg.goal_fraction * scene.goal_radius:.3f}); raise planner.time_limit or try planner.algorithm=kpiece"
        )
    plan = plans[chosen]
    plan.meta.update(
        env=scene.name,
        contact=cfg.contact,
        seed=int(seed),
        solved=True,
        planning_time_s=stats.planning_time_s,
        wall_s=stats.wall_s,
        cpu_s=stats.cpu_s,
        goal_distance_m=float(scene.goal_distance(plan.states[-1])),
        target_path_m=plan.path_length(1),
        hand_path_m=plan.path_length(0),
        propagations=stats.propagations,
        tree_size=result.tree_size,
        search_seed=stats.search_seed,
        attempt_steps=stats.attempt_steps,
        progress_steps=attempt_progress[chosen],
        attempt_progress_steps=stats.attempt_progress_steps,
        **({"executable_fraction": attempt_executable[chosen], "attempt_executable": attempt_executable} if attempt_executable else {}),
        algorithm=cfg.algorithm,
        substeps=cfg.substeps,
        control_dt=scene.control_dt,
        steps=len(plan),
        planner=asdict(cfg),
        content_hash=plan.content_hash(),
    )
    return plan, stats


def expand(scene: Scene, cfg: PlannerConfig, result) -> Plan:
    """OMPL's knots and k-step controls -> one control per step, checked by replay from x_I."""
    model = PushingModel.of(scene, cfg)
    dt = scene.control_dt
    states, invalid = rollout(model, scene.x_I, result.controls, result.steps, dt)
    ends = np.concatenate([[0], np.cumsum(result.steps)])
    deviation = float(np.max(np.abs(states[ends] - result.knots))) if len(result.knots) else np.inf
    problems = [f"the replay leaves OMPL's knots by {deviation * 1000:.3f} mm"] if not deviation <= REPLAY_TOL else []
    _check(scene, states, invalid, problems)
    controls = np.repeat(result.controls, result.steps, axis=0)
    meta = {"replay_deviation_m": deviation, "steps_searched": len(controls)}
    if cfg.shortcut:
        states, controls = shortcut(model, scene, states, controls, cfg.goal_fraction * scene.goal_radius)
        replayed, invalid = rollout(model, scene.x_I, controls, np.ones(len(controls), dtype=int), dt)
        gap = float(np.max(np.abs(replayed - states)))
        _check(scene, replayed, invalid, [f"the shortcut plan's replay differs by {gap:.3g} m"] if gap > 0 else [])
    return Plan(states=states.reshape(-1, 4, 3), controls=controls, durations=np.full(len(controls), dt), meta=meta)


def _check(scene: Scene, flat_states: np.ndarray, invalid: list[int], problems: list[str]) -> None:
    """A replayed plan must stay valid for the scene and end in the goal; else it is a planner bug."""
    states = flat_states.reshape(-1, 4, 3)
    if invalid:
        problems.append(f"the replay meets an invalid state at step {invalid[0]}")
    bad = next((t for t, s in enumerate(states) if scene.state_problem(s) is not None), None)
    if bad is not None:
        problems.append(f"state {bad} is invalid for the scene: {scene.state_problem(states[bad])}")
    if not scene.in_goal(states[-1]):
        problems.append(f"the replay ends {scene.goal_distance(states[-1]):.3f} m from the goal")
    if problems:  # a planner bug, not a user error: keep the traceback
        raise RuntimeError("PC-RRT produced a plan that does not check out: " + "; ".join(problems))


# --- the search's own process (leaper/planning/worker.py says why) ---------------------------
def _search_in_child(scene: Scene, cfg: PlannerConfig, seed: int, progress: Progress | None, tree_max: int):
    cmd = [sys.executable, *(["-S"] if sys.flags.no_site else []), "-m", "leaper.planning.worker"]
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    try:
        pickle.dump((scene.config, cfg, int(seed), progress is not None, int(tree_max)), proc.stdin)
        proc.stdin.close()
        while True:
            try:
                kind, payload = pickle.load(proc.stdout)
            except EOFError:
                proc.wait()
                raise RuntimeError(f"the planner process died (exit code {proc.returncode}) without a result") from None
            if kind == "progress" and progress is not None:
                progress(payload)
            elif kind == "result":
                return payload
            elif kind == "error":
                raise RuntimeError(f"the planner process failed:\n{payload}")
    finally:
        if proc.poll() is None:
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        proc.stdout.close()


# Env settings the planner never reads: MuJoCo's model settings, its randomisation, the observation's
# noise and velocities, the test-time start noise and the episode length. Changing them must not replan.
SIMULATOR_KEYS = ("physics", "randomisation", "obs_noise", "obs_velocities", "start_noise", "horizon")


def config_digest(scene: Scene, cfg: PlannerConfig, seed: int, code_version: str) -> str:
    """Content hash of what determines a plan: the scene as the planner sees it, planner settings,
    seed, planner code.

    The time limit and the progress period are left out: a search stops at its first solution,
    so they decide only whether one is found, not which. So are the env's simulator settings, but for
    the MuJoCo model's (not its thread count) under planner.select=executable, whose choice runs in it.
    """
    planner = {k: v for k, v in asdict(cfg).items() if k not in ("time_limit", "progress_period")}
    skip = set(SIMULATOR_KEYS) - ({"physics"} if cfg.select == "executable" else set())
    seen = {k: v for k, v in asdict(scene.config).items() if k not in skip}
    if "physics" in seen:
        seen["physics"] = {k: v for k, v in seen["physics"].items() if k != "threads"}
    blob = json.dumps({"scene": seen, "planner": planner, "seed": int(seed), "code": code_version}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]
