"""Controllers on the rearrangement scene: plan references, open-loop tracking, iLQR on MuJoCo dynamics."""

import numpy as np
import pytest

from leaper.control.config import ControllerConfig
from leaper.control.controllers import ILQRController, OpenLoopController, make_controller, observed_states, plan_reference
from leaper.control.mujoco_dynamics import MuJoCoDynamics, full_state
from leaper.envs.mjcf import ModelLayout, build_model
from leaper.envs.rearrangement import RearrangementEnv, observation
from leaper.errors import ArtifactError
from leaper.learning.scripted import scripted_push_plan
from leaper.planning.plan import Plan
from leaper.scene import HAND, TARGET


@pytest.fixture(scope="module")
def plan1(scene1):
    return scripted_push_plan(scene1)


def test_plan_reference_splits_held_controls_and_holds_after_the_end(scene1):
    states = np.repeat(scene1.x_I[None], 3, axis=0)
    states[1, HAND, 1] += 0.05
    states[2, HAND, 1] += 0.07
    plan = Plan(states, np.array([[0, 0.25, 0], [0, 0.2, 0]]), np.array([0.2, 0.1]), {"env": "env1"})
    ref, u = plan_reference(plan, 0.1, 5)
    assert ref.shape == (6, 4, 3) and u.shape == (5, 3)
    np.testing.assert_allclose(ref[:4, HAND, 1] - ref[0, HAND, 1], [0, 0.025, 0.05, 0.07])
    np.testing.assert_allclose(u[:3, 1], [0.25, 0.25, 0.2])
    np.testing.assert_allclose(u[3:], 0)  # hold still after the plan
    np.testing.assert_allclose(ref[4:], ref[3:4].repeat(2, 0))


def test_observed_states_invert_the_observation(scene1):
    s = scene1.x_I.copy()
    s[2, 2] = 2.9
    np.testing.assert_allclose(observed_states(observation(s[None])), s[None], atol=1e-6)


def test_mujoco_dynamics_step_and_tangent_space(scene1):
    model = build_model(scene1)
    layout = ModelLayout(model)
    dyn = MuJoCoDynamics(model, substeps=50, fd_eps=1e-3)
    x = full_state(layout, model, scene1.x_I, scene1.cube_size)
    assert dyn.n == 24 and np.allclose(dyn.diff(x, x), 0)
    dx = np.zeros(dyn.n)
    dx[3 * TARGET + 2] = 0.1  # rotate the target by 0.1 rad: a quaternion change, a tangent vector back
    np.testing.assert_allclose(dyn.diff(dyn.perturb(x, dx), x), dx, atol=1e-12)
    x1 = dyn.step(x, np.array([0.1, 0.0, 0.0]))
    # The velocity-servoed hand moves ~1 cm in 0.1 s; the step is a pure function of (x, u).
    assert layout.read_states(x1[: model.nq])[HAND, 0] - scene1.x_I[HAND, 0] == pytest.approx(0.01, abs=1e-3)
    np.testing.assert_array_equal(x1, dyn.step(x, np.array([0.1, 0.0, 0.0])))
    # Free hand motion is smooth: the linearisation predicts a small control change exactly.
    A, B = dyn.linearize(x, np.array([0.1, 0.0, 0.0]))
    x2 = dyn.step(x, np.array([0.1, 0.02, 0.0]))
    np.testing.assert_allclose(dyn.diff(x2, x1)[:3], (B @ np.array([0.0, 0.02, 0.0]))[:3], atol=2e-4)


def test_open_loop_tracks_the_planned_hand_and_replays_the_plan_in_nominal_physics(scene1, plan1):
    env = RearrangementEnv(scene1, num_envs=1, randomise=False, threads=1)
    ctrl = OpenLoopController(scene1, plan1, gain=0.5)
    obs = env.reset(scene1.x_I[None])
    ctrl.reset(env)
    ref, _ = plan_reference(plan1, scene1.control_dt, scene1.horizon)
    hand_err = []
    for t in range(scene1.horizon):
        step = env.step(ctrl.act(obs, t))
        obs = {"observation": step.obs, "desired_goal": step.desired_goal}
        hand_err.append(np.linalg.norm(env.get_states()[0, HAND, :2] - ref[t + 1, HAND, :2]))
    env.close()
    assert max(hand_err) < 0.01
    assert step.success[0]  # the plan was recorded in nominal MuJoCo: replaying it reaches the goal


def test_ilqr_repairs_a_plan_whose_controls_miss(scene1, plan1):
    # The plan's states are a good push, but its controls drift sideways and twist: run open-loop they
    # miss the target's planned path. iLQR, initialised with these controls, must cut the tracking cost.
    moving = (np.abs(plan1.controls).sum(1, keepdims=True) > 0)
    bad = Plan(plan1.states, plan1.controls + moving * np.array([0.04, 0.0, 0.3]), plan1.durations, plan1.meta)
    ctrl = ILQRController(scene1, bad, ControllerConfig(name="ilqr", iterations=3))
    r = ctrl.result
    assert r.cost < 0.75 * r.costs[0]
    assert np.all(np.diff(r.costs) <= 0)
    assert r.K.shape == (scene1.horizon, 3, 24) and np.all(np.isfinite(r.K))
    assert np.all(np.abs(r.U) <= scene1.action_limits + 1e-12)
    # Feedback on the true MuJoCo state: in nominal physics from the plan's start, iLQR follows its own optimum.
    env = RearrangementEnv(scene1, num_envs=2, randomise=False, threads=1)
    obs = env.reset(np.repeat(plan1.states[:1], 2, axis=0))
    ctrl.reset(env)
    for t in range(scene1.horizon):
        u = ctrl.act(obs, t)
        assert u.shape == (2, 3)
        step = env.step(u)
        obs = {"observation": step.obs, "desired_goal": step.desired_goal}
    final = env.get_states()
    env.close()
    planned_final = ModelLayout(ctrl.dynamics.model).read_states(r.X[-1][: ctrl.dynamics.nq])
    assert np.linalg.norm(final[0, TARGET, :2] - planned_final[TARGET, :2]) < 0.02


def test_make_controller_refuses_missing_inputs(scene1, plan1):
    with pytest.raises(ArtifactError, match="checkpoint"):
        make_controller(ControllerConfig(name="policy"), scene1)
    with pytest.raises(ArtifactError, match="plan"):
        make_controller(ControllerConfig(name="open_loop"), scene1)
    other = Plan(plan1.states, plan1.controls, plan1.durations, {**plan1.meta, "env": "env2"})
    with pytest.raises(ArtifactError, match="env2"):
        make_controller(ControllerConfig(name="ilqr"), scene1, plan=other)


def test_tracking_cost_weighs_the_final_target_against_the_goal_centre(scene1, plan1):
    # The plan may end anywhere in the goal disc (and a quasistatic plan replayed in MuJoCo misses it):
    # with terminal=goal the terminal term pulls the target to the goal centre, and nothing else moves.
    from leaper.errors import ConfigError
    from leaper.control.mujoco_dynamics import tracking_cost

    model = build_model(scene1)
    layout = ModelLayout(model)
    dyn = MuJoCoDynamics(model, substeps=50, fd_eps=5e-3)
    ref, u = plan_reference(plan1, scene1.control_dt, scene1.horizon)
    ref[-1, TARGET, :2] = scene1.goal + np.array([0.03, -0.02])  # a plan ending 3.6 cm off centre
    x_ref = np.stack([full_state(layout, model, s, scene1.cube_size) for s in ref])
    goal = tracking_cost(dyn, scene1, ControllerConfig(name="ilqr", terminal="goal"), x_ref, u)
    at_plan = tracking_cost(dyn, scene1, ControllerConfig(name="ilqr", terminal="plan"), x_ref, u)
    final = layout.read_states(goal.x_ref[-1][: model.nq])
    np.testing.assert_allclose(final[TARGET, :2], scene1.goal, atol=1e-12)
    np.testing.assert_allclose(np.delete(final, TARGET, axis=0), np.delete(ref[-1], TARGET, axis=0), atol=1e-9)
    np.testing.assert_array_equal(at_plan.x_ref, x_ref)
    np.testing.assert_array_equal(goal.x_ref[:-1], x_ref[:-1])  # the running cost still tracks the plan
    # Yaw errors weigh w_yaw x (position per cm) per 0.1 rad; a stopped target far from the goal costs mostly terminal.
    cfg = ControllerConfig(name="ilqr")
    assert goal.Q[0][3 * TARGET + 2, 3 * TARGET + 2] == pytest.approx(cfg.w_yaw * cfg.w_target / 0.1**2)
    assert goal.Q_f[3 * TARGET, 3 * TARGET] == pytest.approx((cfg.w_target + cfg.w_terminal) / 0.01**2)
    with pytest.raises(ConfigError, match="terminal"):
        ControllerConfig(name="ilqr", terminal="end").validate()
