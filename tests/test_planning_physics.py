"""The planner's pymunk model: hand-object geometry of the contact models, validity, exact restore."""

import math

import numpy as np
import pymunk
import pytest

from leaper.planning.geometry import penetration_depth
from leaper.planning.physics import PushingModel
from leaper.scene import TARGET
from tests.conftest import load_scene

DT = 0.1


@pytest.fixture(scope="module")
def scene():
    return load_scene("env1")


def start(scene, hand_y=None):
    s = [float(v) for v in scene.x_I.reshape(-1)]
    if hand_y is not None:
        s[1] = hand_y
    return s


def push_then_retreat(model, s, push=6, back=4):
    traj = [s]
    for _ in range(push):
        s, valid = model.step(s, 0.0, 0.25, 0.0, DT)
        assert valid
        traj.append(s)
    for _ in range(back):
        s, valid = model.step(s, 0.0, -0.25, 0.0, DT)
        assert valid
        traj.append(s)
    return np.array(traj).reshape(-1, 4, 3)


def test_penetration_depth_wrapper_handles_apart_and_overlapping_shapes():
    # pymunk 7.4's Shape.shapes_collide asserts on shapes that do not touch; the wrapper returns 0.
    a = pymunk.Poly(None, [(-0.04, -0.04), (0.04, -0.04), (0.04, 0.04), (-0.04, 0.04)])
    b = pymunk.Poly(None, [(-0.04, -0.04), (0.04, -0.04), (0.04, 0.04), (-0.04, 0.04)])
    a.update(pymunk.Transform.identity())
    b.update(pymunk.Transform(tx=0.2))
    assert penetration_depth(a, b) == 0.0
    b.update(pymunk.Transform(tx=0.077))
    assert penetration_depth(a, b) == pytest.approx(0.003, abs=1e-9)


def test_quasistatic_push_moves_the_cube_in_contact_and_stops_it_when_contact_ends(scene):
    traj = push_then_retreat(PushingModel(scene, "quasistatic", 10), start(scene))
    ty = traj[:, TARGET, 1]
    assert ty[0] == ty[1] == ty[2]  # the hand has not reached the target yet
    assert ty[6] - ty[3] == pytest.approx(3 * 0.25 * DT, abs=3e-3)  # then moves with the hand
    np.testing.assert_array_equal(traj[6:, TARGET], np.repeat(traj[6:7, TARGET], 5, axis=0))  # rests once left
    np.testing.assert_array_equal(traj[:, 2:], np.repeat(traj[:1, 2:], len(traj), axis=0))  # cubes 2, 3 untouched


def test_weld_carries_the_target_after_first_contact(scene):
    traj = push_then_retreat(PushingModel(scene, "weld", 10), start(scene))
    rel = traj[:, TARGET, :2] - traj[:, 0, :2]
    assert traj[2, TARGET, 1] == traj[0, TARGET, 1]  # not yet touched
    # from first contact on the target keeps its place on the hand, also when the hand retreats
    np.testing.assert_allclose(rel[3:], np.repeat(rel[3:4], len(rel) - 3, axis=0), atol=1e-9)
    assert traj[-1, TARGET, 1] < traj[6, TARGET, 1] - 0.09
    assert scene.state_problem(traj[-1]) is None  # welded without interpenetration


def test_dynamic_pushes_like_quasistatic_here_but_is_a_different_model(scene):
    qs = push_then_retreat(PushingModel(scene, "quasistatic", 10), start(scene))
    dyn = push_then_retreat(PushingModel(scene, "dynamic", 10), start(scene))
    assert dyn[6, TARGET, 1] > dyn[0, TARGET, 1] + 0.05
    assert not np.array_equal(qs, dyn)


def test_hand_into_a_wall_is_invalid():
    scene = load_scene("env2")
    model = PushingModel(scene, "quasistatic", 10)
    s = start(scene)
    s[0], s[1] = 0.5, 0.30  # fingertips 3 cm short of the wall (y = 0.38); the target moved aside
    s[3], s[4] = 0.15, 0.15
    ok, valid = model.step(s, 0.0, 0.1, 0.0, DT)
    assert valid
    _, valid = model.step(ok, 0.0, 0.25, 0.0, DT)
    assert not valid


def test_a_step_is_a_pure_function_of_state_and_control(scene):
    """Exact restore: the same control from the same state gives bit-identical results, whatever
    ran before (pymunk caches contacts; the model builds a fresh Space for every contact step)."""
    model = PushingModel(scene, "quasistatic", 10)
    rng = np.random.default_rng(3)
    s = start(scene, 0.14)
    s[6], s[7] = 0.52, 0.30  # cube 2 right behind the target: a two-contact push
    cases = [(s, (0.02, 0.25, 0.8)), (s, (0.2, 0.1, -2.0)), (start(scene, 0.14), (-0.1, 0.2, 1.0))]
    first = [model.step(st, *u, DT) for st, u in cases]
    assert first[0][0][7] != s[7]  # cube 2 was pushed through the target
    for _ in range(200):  # unrelated history, incl. contacts
        st = cases[rng.integers(len(cases))][0]
        model.step(st, *rng.uniform(-1, 1, 3) * scene.action_limits, DT)
    again = [model.step(st, *u, DT) for st, u in cases]
    assert again == first
    for mode in ("weld", "dynamic"):
        m = PushingModel(scene, mode, 10)
        a = m.step(s, 0.0, 0.25, 0.5, DT)
        m.step(cases[2][0], -0.1, 0.2, 1.0, DT)
        assert m.step(s, 0.0, 0.25, 0.5, DT) == a


def test_reach_test_skips_the_engine_only_when_no_cube_can_be_touched(scene):
    model = PushingModel(scene, "quasistatic", 10)
    far = start(scene)
    far[0], far[1] = 0.9, 0.7
    model.step(far, 0.25, 0.25, 2.5, DT)
    assert model.simulated == 0
    model.step(start(scene, 0.13), 0.0, 0.25, 0.0, DT)
    assert model.simulated == 1
    # Exhaustive check on random controls near the cubes: a skipped step equals the engine's result.
    rng = np.random.default_rng(0)
    for _ in range(200):
        s = start(scene)
        s[0] += rng.uniform(-0.15, 0.15)
        s[1] = rng.uniform(0.02, 0.14)
        s[2] = rng.uniform(-math.pi, math.pi)
        u = rng.uniform(-1, 1, 3) * scene.action_limits
        before = model.simulated
        out, _ = model.step(s, *u, DT)
        if model.simulated == before:
            engine = model._simulate(s, *u, DT, False, [0, 1, 2])
            np.testing.assert_allclose(engine[3:], out[3:], atol=1e-9)
