"""Controllers on the rearrangement scene: plan references, open-loop tracking, iLQR on MuJoCo dynamics."""

import numpy as np
import pytest

from leaper.control.config import ControllerConfig
from leaper.control.controllers import ILQRController, OpenLoopController, make_controller, observed_states, plan_reference
from leaper.control.mujoco_dynamics import MuJoCoDynamics, full_state
from leaper.envs.mjcf import ModelLayout, build_model
from leaper.envs.rearrangement import RearrangementEnv, observation
from leaper.errors import ArtifactError, ConfigError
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


def test_a_plan_crossing_pi_gives_a_continuous_yaw_reference_and_hinge(scene1):
    # The hand turns +0.3 rad per knot through +pi: wrapped, its yaw jumps from ~3.04 to ~-2.94.
    # The hinge in MuJoCo is unwrapped, so the reference (and the qpos it becomes) must not jump.
    yaws = 2.5 + 0.3 * np.arange(6)
    states = np.repeat(scene1.x_I[None], 6, axis=0)
    states[:, HAND, 2] = (yaws + np.pi) % (2 * np.pi) - np.pi
    states[:, TARGET, 2] = -states[:, HAND, 2]  # a cube crossing -pi the other way
    plan = Plan(states, np.tile([0.0, 0.0, 1.5], (5, 1)), np.full(5, 0.2), {"env": "env1"})
    ref, _ = plan_reference(plan, 0.1, 10)
    assert np.abs(np.diff(ref[:, :, 2], axis=0)).max() < 0.16  # 0.15 rad per 0.1 s step, never 2 pi
    np.testing.assert_allclose(ref[10, HAND, 2], yaws[-1])  # 4.0 rad: beyond pi, as the hinge turns
    model = build_model(scene1)
    layout = ModelLayout(model)
    hinge = np.array([full_state(layout, model, s, scene1.cube_size)[layout.hand_qpos[2]] for s in ref])
    assert np.abs(np.diff(hinge)).max() < 0.16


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
    assert r.K.shape == (scene1.horizon, 3, ctrl.dynamics.n) and np.all(np.isfinite(r.K))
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


def test_pose_jacobians_skip_only_columns_that_are_the_identity(scene1, plan1):
    # Pose coordinates give a body that stays clear of everything (and at rest, for a cube) the
    # identity column without rollouts. That shortcut must agree with perturbing every column.
    from leaper.control.ilqr import rollout

    model = build_model(scene1)
    layout = ModelLayout(model)
    dyn = MuJoCoDynamics(model, substeps=50, fd_eps=2e-3, coords="pose")
    assert dyn.n == 12
    ref, u = plan_reference(plan1, scene1.control_dt, scene1.horizon)
    X = rollout(dyn, full_state(layout, model, ref[0], scene1.cube_size), u)
    engaged = dyn.engaged(X[:-1], u)
    pushing = np.flatnonzero(engaged[:, HAND] & engaged[:, TARGET])
    free = np.flatnonzero(~engaged[:, TARGET])
    assert len(pushing) >= 3 and len(free) >= 1 and not engaged[:, 2:].all()  # the clutter is mostly left alone
    steps = np.concatenate([pushing[:: max(1, len(pushing) // 4)], free[:2]])
    A, B = dyn.linearize_trajectory(X[steps], u[steps])
    dyn.dense = True
    A_dense, B_dense = dyn.linearize_trajectory(X[steps], u[steps])
    np.testing.assert_allclose(A, A_dense, atol=1e-2)
    np.testing.assert_allclose(B, B_dense, atol=1e-9)
    # Pushing really couples hand and target: the target's x, y respond to the hand's pose.
    assert np.abs(A_dense[: len(steps) - 2, 3 * TARGET : 3 * TARGET + 2, 0:2]).max() > 0.1


def test_receding_horizon_re_solves_from_each_episode_state_and_reports_every_solve(scene1, plan1):
    cfg = ControllerConfig(name="ilqr", iterations=1, replan_every=5, window=5, window_iterations=2)
    ctrl = ILQRController(scene1, plan1, cfg, horizon=15)
    env = RearrangementEnv(scene1, num_envs=2, randomise=False, threads=1)
    starts = np.repeat(plan1.states[:1], 2, axis=0)
    starts[1, TARGET, :2] += [0.01, -0.01]  # a start the plan solve never saw
    obs = env.reset(starts)
    ctrl.reset(env)
    for t in range(15):
        if t == 10:
            x_now = [np.concatenate([d.qpos, d.qvel]) for d in env.datas]
        step = env.step(ctrl.act(obs, t))
        obs = {"observation": step.obs, "desired_goal": step.desired_goal}
        if t == 10:  # the window solved at t = 10 starts from each env's own MuJoCo state
            for i in range(2):
                assert ctrl.windows[i][0] == 10
                np.testing.assert_allclose(ctrl.windows[i][1].X[0], x_now[i])
    env.close()
    info = ctrl.info()
    w = info["windows"]
    assert w["solves"] == 6 and sum(w["reasons"].values()) == 6  # t = 0, 5, 10 for each of the 2 episodes
    for s in w["per_solve"]:
        assert s["steps"] == 5 and s["iterations"] <= 2 and s["cost"] <= s["cost_initial"]
        assert s["reason"] in ("converged", "stationary", "stalled_no_descent", "max_iterations")
    assert info["reason"] in ("converged", "stationary", "stalled_no_descent", "max_iterations", "time_limit")


def test_windows_track_the_plan_solve_or_the_plan_and_end_on_the_goal_term(scene1, plan1):
    refs = {}
    for ref in ("solve", "plan"):
        ctrl = ILQRController(scene1, plan1, ControllerConfig(name="ilqr", iterations=2, replan_every=5, window=5, window_reference=ref),
                              horizon=15)
        X, U = (ctrl.cost.x_ref, ctrl.cost.u_ref) if ref == "plan" else (ctrl.result.X, ctrl.result.U)
        mid = ctrl.window_cost(5)
        np.testing.assert_array_equal(mid.x_ref, X[5:11])
        np.testing.assert_array_equal(mid.u_ref, U[5:10])
        end = ctrl.window_cost(12)  # the last window: 3 steps, the task's terminal term on the goal centre
        assert end.horizon == 3
        np.testing.assert_array_equal(end.x_ref[-1], ctrl.cost.x_ref[15])
        np.testing.assert_array_equal(end.Q_f, ctrl.cost.Q_f)
        refs[ref] = mid.u_ref
    assert not np.allclose(refs["solve"], refs["plan"])  # the solve moved the controls: the two references differ
    with pytest.raises(ConfigError, match="window_reference"):
        ControllerConfig(name="ilqr", window_reference="optimum").validate()


def test_receding_horizon_skips_the_padding_of_a_partial_batch(scene1, plan1):
    cfg = ControllerConfig(name="ilqr", iterations=1, replan_every=5, window=5, window_iterations=1)
    ctrl = ILQRController(scene1, plan1, cfg, horizon=10)
    env = RearrangementEnv(scene1, num_envs=2, randomise=False, threads=1)
    obs = env.reset(np.repeat(plan1.states[:1], 2, axis=0))
    ctrl.reset(env, np.array([True, False]))  # env 1 pads: evaluate drops its episode
    for t in range(10):
        u = ctrl.act(obs, t)
        np.testing.assert_array_equal(u[1], 0.0)
        step = env.step(u)
        obs = {"observation": step.obs, "desired_goal": step.desired_goal}
    env.close()
    assert ctrl.windows[1] is None and ctrl.info()["windows"]["solves"] == 2  # t = 0 and 5, env 0 only
    assert ctrl.episodes == 1


def test_ilqr_plans_on_the_same_nominal_physics_as_the_env(scene1):
    # The env's nominal physics is build_model plus the randomiser's nominal draw (it rewrites the
    # contact pairs' frictions); iLQR's model must be that one, or its predictions are of another world.
    from leaper.control.controllers import nominal_model

    env = RearrangementEnv(scene1, num_envs=1, randomise=False, threads=1)
    env.reset(scene1.x_I[None])
    m = nominal_model(scene1)
    for key in ("pair_friction", "geom_friction", "body_mass", "body_inertia"):
        np.testing.assert_array_equal(getattr(m, key), getattr(env.models[0], key), err_msg=key)
    x = full_state(ModelLayout(m), m, scene1.x_I, scene1.cube_size)
    u = np.array([0.0, 0.25, 0.0])
    dyn = MuJoCoDynamics(m, substeps=env.substeps)
    x1 = x
    for _ in range(15):  # the hand drives into the target and pushes it: identical in both
        x1 = dyn.step(x1, u)
        env.step(u[None])
    np.testing.assert_allclose(env.get_states()[0], ModelLayout(m).read_states(x1[: m.nq]), atol=1e-6)
    env.close()


def test_multiple_shooting_plan_solve_starts_from_the_plan_states_and_reports_its_gaps(scene1, plan1):
    from leaper.control.ilqr import rollout

    ctrl = ILQRController(scene1, plan1, ControllerConfig(name="ilqr", iterations=3, shooting="multiple"), horizon=15)
    info = ctrl.info()
    assert info["gap_initial"] > 0  # the pymunk plan's states are not a MuJoCo rollout: there are gaps to close
    r = ctrl.result
    if info["gap_final"] == 0.0:  # closed: the trajectory is the rollout of its controls from the plan's start
        np.testing.assert_allclose(r.X, rollout(ctrl.dynamics, ctrl.cost.x_ref[0], r.U), atol=1e-9)
        assert not r.reason.startswith("infeasible")
    else:
        assert r.reason.startswith("infeasible_") and not r.converged
    with pytest.raises(ConfigError, match="shooting"):
        ControllerConfig(name="ilqr", shooting="direct").validate()
