"""The geodesic progress of a plan (planner.select=progress): distances around walls, and which attempt is kept."""

from dataclasses import replace

import numpy as np
import pytest

from leaper.planning import PlannerConfig, plan_scene
from leaper.planning.pcrrt import attempt_seeds
from leaper.planning.progress import GeodesicField, progress_steps
from leaper.scene import TARGET
from tests.conftest import load_scene

GRID = 1.0 / np.cos(np.pi / 8)  # an 8-connected grid's shortest path is at most this much longer than the straight line


def test_without_walls_the_geodesic_distance_is_the_straight_line():
    scene = load_scene("env1")
    field = GeodesicField.of(scene)
    xy = np.random.default_rng(0).uniform([0.05, 0.05], [0.95, 0.75], size=(200, 2))
    straight = np.linalg.norm(xy - scene.goal, axis=1)
    g = field(xy)
    assert np.all(g >= straight - field.cell) and np.all(g <= GRID * straight + field.cell)


def test_env3_geodesic_distance_goes_round_the_wall_through_a_gap():
    scene = load_scene("env3")
    field = GeodesicField.of(scene)
    a, b = scene.x_I[TARGET, :2], scene.goal
    (x0, x1, y0, y1), r = scene.table, scene.cube_size / np.sqrt(2)
    (cx, cy, sx, sy, _), = scene.walls
    # Any path of the target's centre passes the wall's ends by at least the half-diagonal r on either side (the right
    # gap, or the left one between the wall and the table's edge): through the corner points of that inflated end.
    def via(x):
        p, q = np.array([x, cy - sy / 2]), np.array([x, cy + sy / 2])
        return np.linalg.norm(a - p) + sy + np.linalg.norm(q - b)
    lower = min(via(cx + sx / 2 + r), via(cx - sx / 2 - r))
    g = float(field(a))
    assert lower <= g <= 1.15 * lower  # the field's disc is a 16-gon and its grid 8-connected: a little longer
    assert g > np.linalg.norm(a - b) + 0.4  # the straight line (0.44 m) runs through the wall
    # beside the gap, the geodesic distance is nearly the straight one; behind the wall at the left end, far larger
    assert field(np.array([0.93, 0.64])) == pytest.approx(0.43, abs=0.02)
    assert float(field(np.array([0.3, 0.3]))) > float(field(np.array([0.7, 0.3])))


def test_progress_steps_count_steps_until_a_fraction_of_the_way_round_the_wall():
    scene = load_scene("env3")
    field = GeodesicField.of(scene)
    g0 = float(field(scene.x_I[TARGET, :2]))

    def pushed(waypoints, steps_each=10):
        points = [scene.x_I[TARGET, :2]]
        for w in waypoints:
            points += list(np.linspace(points[-1], w, steps_each + 1)[1:])
        states = np.repeat(scene.x_I[None], len(points), axis=0)
        states[:, TARGET, :2] = points
        return states

    right = pushed([[0.93, 0.3], [0.93, 0.64], [0.5, 0.64]])  # towards the gap at once
    left_first = pushed([[0.2, 0.2], [0.5, 0.2], [0.93, 0.3], [0.93, 0.64], [0.5, 0.64]])  # away, back, then round
    k = progress_steps(field, right, 0.25)
    assert 1 <= k <= 10 and float(field(right[k, TARGET, :2])) <= 0.75 * g0 < float(field(right[k - 1, TARGET, :2]))
    assert progress_steps(field, left_first, 0.25) == k + 20  # the same pushes, after 20 steps that made none
    assert progress_steps(field, right, 0.9) > progress_steps(field, right, 0.5) > k
    assert progress_steps(field, right[:3], 0.25) == 2  # never reached: all the steps


def test_select_progress_keeps_the_attempt_fewest_steps_from_the_goal_in_geodesic_progress():
    scene = load_scene("env1")
    cfg = PlannerConfig(contact="weld", time_limit=120.0, attempts=4)
    shortest, s_stats = plan_scene(scene, cfg, 0)
    chosen, p_stats = plan_scene(scene, replace(cfg, select="progress"), 0)
    assert s_stats.attempt_steps == p_stats.attempt_steps and s_stats.attempt_progress_steps == p_stats.attempt_progress_steps
    field = GeodesicField.of(scene)
    seeds, progress = attempt_seeds(0, 4), p_stats.attempt_progress_steps
    singles = [plan_scene(scene, replace(cfg, attempts=1), s)[0] for s in seeds]
    assert progress == [progress_steps(field, p.states, cfg.progress_fraction) for p in singles]
    best = min(range(4), key=lambda k: (progress[k], len(singles[k]), k))
    assert p_stats.search_seed == seeds[best] and chosen.meta["progress_steps"] == progress[best]
    np.testing.assert_array_equal(chosen.states, singles[best].states)
    fewest = min(range(4), key=lambda k: (len(singles[k]), k))
    assert shortest.meta["search_seed"] == seeds[fewest]
    assert best != fewest  # the two rules keep different plans here, so the test sees which rule was applied


def test_a_goal_nearer_a_wall_than_the_half_diagonal_still_gets_a_field():
    scene = load_scene("env3", ["env.goal.position=[0.5,0.5]"])  # 4 cm above the wall's top face: the target's face can touch it
    field = GeodesicField.of(scene)
    assert np.all(np.isfinite(field.distance))
    assert float(field(scene.goal)) <= 0.05  # to the nearest free cell (2 cm) and back: small, not unreachable
    assert float(field(scene.x_I[TARGET, :2])) > 0.8  # and from x_I the way is still round the wall
