"""PC-RRT's search (King et al. 2015) on OMPL's control planners, with the pymunk propagator.

The planning problem of the paper's Sec. 2.1:
- state space: SE(2)^4 (hand, target, cube 2, cube 3), x/y bounded by the table; the target's
  subspace is weighted (`planner.target_weight`) in the distance, so nearest-neighbour queries
  favour tree nodes whose *target* is near a sample: it is the target that must travel.
- control space: the hand's SE(2) world-frame velocity within the action limits, held for
  min..max control steps of env.control_dt (OMPL's propagation step size).
- propagator: one control step of `PushingModel` (OMPL calls it once per step).
- validity: on the table, nothing in a wall, no interpenetration (computed inside the propagator
  on the state it just made, and looked up by the validity checker; see `_Problem.valid`).
- goal: the target within `goal_fraction * goal radius` of the goal, as a sampleable goal region.

This module imports OMPL and must run in a process of its own: OMPL seeds its planners and
samplers from a global seed that `RNG.setSeed` may set only before the first sampler exists
(later calls are ignored), so `plan_scene` runs each search in a fresh child process.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from leaper.planning.config import PlannerConfig
from leaper.planning.physics import PushingModel
from leaper.scene import Scene


@dataclass
class SearchResult:
    """What a search returns to the parent process (plain data, picklable)."""

    solved: bool
    knots: np.ndarray  # [K+1, 12] states at the ends of the controls
    controls: np.ndarray  # [K, 3]
    steps: np.ndarray  # [K] control steps each control is held
    planning_time_s: float
    cpu_s: float  # CPU time of the search process during solve(): robust to a shared machine
    propagations: int
    simulated: int  # propagations that ran the pymunk engine (the rest were contact-free)
    tree_size: int
    best_goal_distance_m: float
    tree_edges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 12)))  # parent, child states


class _Problem:
    """The Python callbacks OMPL calls: propagator, validity checker, goal distance."""

    def __init__(self, scene: Scene, cfg: PlannerConfig):
        self.scene = scene
        self.model = PushingModel.of(scene, cfg)
        self.goal = (float(scene.goal[0]), float(scene.goal[1]))
        self.propagations = 0
        self.goal_evaluations = 0
        self.best = math.inf
        self._last = None  # (hand x, hand y, target x, target y) of the last propagated state
        self._last_valid = False

    def propagate(self, start, control, duration, result) -> None:
        s = [0.0] * 12
        for i in range(4):
            b = start[i]
            s[3 * i], s[3 * i + 1], s[3 * i + 2] = b.getX(), b.getY(), b.getYaw()
        out, valid = self.model.step(s, control[0], control[1], control[2], duration)
        for i in range(4):
            b = result[i]
            b.setXY(out[3 * i], out[3 * i + 1])
            b.setYaw(out[3 * i + 2])
        self.propagations += 1
        self._last = (out[0], out[1], out[3], out[4])
        self._last_valid = valid

    def valid(self, state) -> bool:
        # OMPL checks each state right after propagating it: the propagator already judged it
        # (it has the geometry at hand), so match it by coordinates and only compute otherwise.
        h, t = state[0], state[1]
        if self._last == (h.getX(), h.getY(), t.getX(), t.getY()):
            return self._last_valid
        return self.model.problem(read_state(state)) is None

    def goal_distance(self, state) -> float:
        t = state[1]
        d = math.hypot(t.getX() - self.goal[0], t.getY() - self.goal[1])
        self.goal_evaluations += 1
        if d < self.best:
            self.best = d
        return d


def read_state(state) -> list[float]:
    out = []
    for i in range(4):
        b = state[i]
        out += [b.getX(), b.getY(), b.getYaw()]
    return out


def write_state(state, values) -> None:
    for i in range(4):
        b = state[i]
        b.setXY(float(values[3 * i]), float(values[3 * i + 1]))
        b.setYaw(float(values[3 * i + 2]))


def search(scene: Scene, cfg: PlannerConfig, seed: int, progress=None, tree_max: int = 0) -> SearchResult:
    """Run one PC-RRT search from the scene's x_I. Call once per process (see the module doc)."""
    from ompl import base as ob
    from ompl import control as oc
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_ERROR)
    # OMPL ignores seed 0 ("cannot be 0"): shift by one so every user seed is deterministic.
    ou.RNG.setSeed(int(seed) + 1)

    problem = _Problem(scene, cfg)
    x0, x1, y0, y1 = scene.table
    space = ob.CompoundStateSpace()
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, x0)
    bounds.setHigh(0, x1)
    bounds.setLow(1, y0)
    bounds.setHigh(1, y1)
    for i in range(4):
        se2 = ob.SE2StateSpace()
        se2.setBounds(bounds)
        space.addSubspace(se2, cfg.target_weight if i == 1 else 1.0)
    projection = _register_projection(ob, space, scene, cfg)

    controls = oc.RealVectorControlSpace(space, 3)
    cb = ob.RealVectorBounds(3)
    for k, lim in enumerate(scene.action_limits):
        cb.setLow(k, -float(lim))
        cb.setHigh(k, float(lim))
    controls.setBounds(cb)

    ss = oc.SimpleSetup(controls)
    si = ss.getSpaceInformation()
    si.setPropagationStepSize(scene.control_dt)
    si.setMinMaxControlDuration(cfg.min_control_steps, cfg.max_control_steps)
    ss.setStatePropagator(problem.propagate)
    ss.setStateValidityChecker(problem.valid)

    start = space.allocState()
    write_state(start, scene.x_I.reshape(-1))
    ss.setStartState(start)
    goal = _make_goal(ob, si, scene, cfg, problem, seed)
    ss.setGoal(goal)
    planner = _make_planner(oc, ob, si, scene, cfg)
    ss.setPlanner(planner)
    ss.setup()
    projection.set_cells()

    t0 = time.perf_counter()
    deadline = t0 + cfg.time_limit
    next_report = [t0 + cfg.progress_period]

    def done() -> bool:
        now = time.perf_counter()
        if progress is not None and now >= next_report[0]:
            next_report[0] = now + cfg.progress_period
            progress(
                {"elapsed_s": now - t0, "tree_size": problem.goal_evaluations, "best_goal_distance_m": problem.best,
                 "propagations": problem.propagations}
            )
        return now >= deadline

    c0 = time.process_time()
    status = ss.solve(ob.PlannerTerminationCondition(done))
    elapsed = time.perf_counter() - t0
    cpu = time.process_time() - c0
    solved = bool(status) and ss.haveExactSolutionPath()
    knots = np.zeros((0, 12))
    ctrl = np.zeros((0, 3))
    steps = np.zeros(0, dtype=int)
    if solved:
        path = ss.getSolutionPath()
        knots = np.array([read_state(path.getState(i)) for i in range(path.getStateCount())])
        ctrl = np.array([[path.getControl(i)[k] for k in range(3)] for i in range(path.getControlCount())])
        steps = np.rint(np.array([path.getControlDuration(i) for i in range(path.getControlCount())]) / scene.control_dt).astype(int)
    edges = _tree_edges(ob, ss, si, tree_max) if tree_max > 0 else np.zeros((0, 2, 12))
    return SearchResult(
        solved=solved,
        knots=knots,
        controls=ctrl,
        steps=steps,
        planning_time_s=elapsed,
        cpu_s=cpu,
        propagations=problem.propagations,
        simulated=problem.model.simulated,
        tree_size=problem.goal_evaluations,
        best_goal_distance_m=problem.best,
        tree_edges=edges,
    )


def _make_goal(ob, si, scene: Scene, cfg: PlannerConfig, problem: _Problem, seed: int):
    radius = cfg.goal_fraction * scene.goal_radius
    x0, x1, y0, y1 = scene.table
    gx, gy = problem.goal

    class TargetInGoal(ob.GoalSampleableRegion):
        """Target within the goal disc; samples put the target in the disc, the rest anywhere."""

        def __init__(self):
            super().__init__(si)
            self.setThreshold(radius)
            self.rng = np.random.default_rng(seed)  # goal samples follow the run's seed too

        def distanceGoal(self, state) -> float:
            return problem.goal_distance(state)

        def sampleGoal(self, state) -> None:
            r = radius * math.sqrt(self.rng.uniform())
            a = self.rng.uniform(-math.pi, math.pi)
            v = [self.rng.uniform(x0, x1), self.rng.uniform(y0, y1), self.rng.uniform(-math.pi, math.pi)] * 4
            v[3], v[4] = gx + r * math.cos(a), gy + r * math.sin(a)
            write_state(state, v)

        def maxSampleCount(self) -> int:
            return 2**31 - 1

    return TargetInGoal()


def _register_projection(ob, space, scene: Scene, cfg: PlannerConfig) -> None:
    """KPIECE1's (and Syclop's) grid: target x, y and hand x, y, with cells of `planner.cell_*`."""

    class TargetHandXY(ob.ProjectionEvaluator):
        def getDimension(self) -> int:
            return 4

        def set_cells(self) -> None:
            # The bindings only offer setCellSizes(dim, size), which needs the cell vector that
            # OMPL sizes in setup(): call this after setup, before solving.
            for k, size in enumerate((cfg.cell_target, cfg.cell_target, cfg.cell_hand, cfg.cell_hand)):
                self.setCellSizes(k, size)

        def project(self, state, projection) -> None:
            t, h = state[1], state[0]
            projection[0] = t.getX()
            projection[1] = t.getY()
            projection[2] = h.getX()
            projection[3] = h.getY()

    proj = TargetHandXY(space)
    space.registerDefaultProjection(proj)
    _keep_alive.append(proj)
    return proj


_keep_alive: list = []  # Python subclasses handed to OMPL must outlive the search


def _make_planner(oc, ob, si, scene: Scene, cfg: PlannerConfig):
    if cfg.algorithm == "rrt":
        p = oc.RRT(si)
        p.setGoalBias(cfg.goal_bias)
        return p
    if cfg.algorithm == "kpiece":
        return oc.KPIECE1(si)
    if cfg.algorithm == "est":
        return oc.EST(si)
    # Syclop: a high-level lead through a grid decomposition of the target's (x, y).
    x0, x1, y0, y1 = scene.table
    b = ob.RealVectorBounds(2)
    b.setLow(0, x0)
    b.setHigh(0, x1)
    b.setLow(1, y0)
    b.setHigh(1, y1)

    class TargetGrid(oc.GridDecomposition):
        def project(self, state, coord) -> None:
            t = state[1]
            coord[0] = t.getX()
            coord[1] = t.getY()

        def sampleFullState(self, sampler, coord, state) -> None:
            sampler.sampleUniform(state)
            t = state[1]
            t.setXY(coord[0], coord[1])

    grid = TargetGrid(cfg.syclop_grid, 2, b)
    _keep_alive.append(grid)
    return oc.SyclopRRT(si, grid) if cfg.algorithm == "syclop_rrt" else oc.SyclopEST(si, grid)


def _tree_edges(ob, ss, si, tree_max: int) -> np.ndarray:
    """Edges of the search tree (parent state, child state), at most `tree_max` of them."""
    data = ob.PlannerData(si)
    ss.getPlannerData(data)
    edges = []
    states = {}

    def state_of(v):
        if v not in states:
            states[v] = read_state(data.getVertex(v).getState())
        return states[v]

    for v in range(data.numVertices()):
        for w in data.getEdges(v):
            edges.append((state_of(v), state_of(w)))
            if len(edges) >= tree_max:
                return np.asarray(edges)
    return np.asarray(edges).reshape(-1, 2, 12)
