"""The benchmark scripts' own logic: the sample-efficiency summary never pools runs of different
learning settings; the plan diagnostic tells a push from a pull."""

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _summary_module(name: str = "sample_efficiency_summary"):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _file(path: Path, runs: list[dict]) -> None:
    path.write_text(json.dumps({"benchmark": "sample_efficiency", "env": "env1", "threshold": 0.8, "max_episodes": 3000, "runs": runs}))


def test_runs_of_different_settings_are_summarised_apart(tmp_path):
    mod = _summary_module()
    run = {"alpha": 0.5, "trained_episodes": 1000, "wall_s": 1.0, "curve": [(0, 0.0)]}
    _file(tmp_path / "a.json", [{**run, "seed": 0, "episodes_to_threshold": 1000, "settings": {"agent.action_l2": 0.05}},
                                {**run, "seed": 1, "episodes_to_threshold": 1200, "settings": {"agent.action_l2": 0.05}}])
    _file(tmp_path / "b.json", [{**run, "seed": 0, "episodes_to_threshold": 1600}])  # an old file: no settings
    _file(tmp_path / "c.json", [{**run, "seed": 0, "episodes_to_threshold": 1300, "settings": {"agent.action_l2": 1.0}}])
    summary = mod.summarise(mod.load_runs("env1", tmp_path))
    assert summary["alpha=0.5 [agent.action_l2=0.05]"]["episodes_to_threshold"] == [1000, 1200]
    assert summary["alpha=0.5 [agent.action_l2=1.0]"]["episodes_to_threshold"] == [1300]
    assert summary["alpha=0.5 [settings not recorded]"]["episodes_to_threshold"] == [1600]
    assert len(summary) == 3


def test_a_pull_is_told_from_a_push_and_a_still_target():
    import numpy as np

    pulls = _summary_module("plan_pulls").pulls
    hand = lambda y: [0.5, y, 0.0]  # noqa: E731
    # step 0: hand below the target moves up and the target moves up, away from it: a push;
    # step 1: the hand is above the target and the target moves up, towards it: a pull (weld only);
    # step 2: the target stays.
    states = np.array([[hand(0.08), [0.5, 0.20, 0.0]], [hand(0.35), [0.5, 0.22, 0.0]],
                       [hand(0.40), [0.5, 0.30, 0.0]], [hand(0.40), [0.5, 0.30, 0.0]]])
    states = np.concatenate([states, np.zeros((4, 2, 3))], axis=1)  # the two other cubes, unused
    out = pulls(states)
    assert out[0] == 0 and out[1] == 1 and np.isnan(out[2])


def test_eval_shards_pool_into_one_evaluation_and_refuse_anything_else():
    import pytest

    pool = _summary_module("eval_shards").pool

    def shard(first, outcomes, **settings):
        rows = [{"episode": first + k, "success": ok, "final_distance": 0.01 if ok else 0.2, "fault": False}
                for k, ok in enumerate(outcomes)]
        return {"controller": "ilqr", "env": "env1", "seed": 1000, "wall_s": 10.0, "per_episode": rows,
                "settings": {"randomise": True, "first_episode": first, **settings}}

    out = pool([shard(0, [True, False, True]), shard(2, [True, True]), shard(4, [False])])  # episode 2 in two shards
    assert out["episodes"] == 5 and out["successes"] == 3 and out["episode_ids"] == "0-4"
    assert out["repeated_episodes_agree"] == [2] and out["shards"] == 3
    with pytest.raises(ValueError, match="run twice with different outcomes"):
        pool([shard(0, [True, False, True]), shard(2, [False])])
    with pytest.raises(ValueError, match="settings differ in randomise"):
        pool([shard(0, [True]), shard(1, [True], randomise=False)])
    assert pool([shard(0, [True]), shard(5, [False])])["episode_ids"] == "0, 5"
    assert pool([shard(0, [True], num_envs=12), shard(1, [False], num_envs=4)])["episodes"] == 2  # iLQR: batch size inert
    policy = [{**shard(0, [True], num_envs=12), "controller": "policy"}, {**shard(1, [True], num_envs=4), "controller": "policy"}]
    with pytest.raises(ValueError, match="settings differ in num_envs"):
        pool(policy)  # a policy's batched forward pass rounds by batch size
    plan = {"env": "env1", "steps": 61}
    copies = [shard(0, [True], plan={**plan, "path": "a/plan.npz"}), shard(1, [True], plan={**plan, "path": "b/plan.npz"})]
    assert pool(copies)["episodes"] == 2  # one plan read from two places
    with pytest.raises(ValueError, match="settings differ in plan"):
        pool([copies[0], shard(1, [True], plan={**plan, "steps": 62})])


def test_a_paired_evaluation_counts_discordant_episodes_and_refuses_other_episodes():
    """`eval_shards.py --paired`: the exact McNemar test on the episodes where exactly one controller succeeds, and only
    against an evaluation of the same episodes (env, eval seed, episode ids)."""
    import pytest
    from scipy.stats import binomtest

    from leaper.stats import paired_comparison

    paired = _summary_module("eval_shards").paired
    rows = lambda outcomes: [{"episode": i, "success": ok} for i, ok in enumerate(outcomes)]  # noqa: E731
    ilqr = {"env": "env2", "seed": 1000, "per_episode": rows([1, 1, 1, 1, 1, 1, 1, 0, 0, 1])}
    open_loop = {"env": "env2", "seed": 1000, "controller": "open_loop", "per_episode": rows([1, 0, 0, 0, 0, 0, 0, 1, 0, 1])}
    out = paired(ilqr, open_loop, "ol")
    assert (out["both"], out["only_this"], out["only_other"], out["neither"]) == (2, 6, 1, 1)
    assert out["exact_mcnemar_p"] == pytest.approx(binomtest(6, 7, 0.5).pvalue) == pytest.approx(16 / 128)
    assert out["per_episode_success"] == [bool(x) for x in [1, 0, 0, 0, 0, 0, 0, 1, 0, 1]]
    assert paired_comparison([True, False], [True, False])["exact_mcnemar_p"] == 1.0  # no discordant pairs
    with pytest.raises(ValueError, match="seed 7 vs 1000"):
        paired(ilqr, {**open_loop, "seed": 7}, "ol")
    with pytest.raises(ValueError, match="episode ids 0-8 vs 0-9"):
        paired(ilqr, {**open_loop, "per_episode": open_loop["per_episode"][:9]}, "ol")


def test_planning_time_plans_the_shipped_scenes_as_leaper_plan_composes_them():
    """The benchmark once merged a scene file over the bare schema, which a scene's defaults list broke."""
    mod = _summary_module("planning_time")
    scene = mod.load_scene("env3")
    assert scene.name == "env3" and len(scene.config.walls) == 1
    from leaper.planning.config import PlannerConfig

    row = mod.trial(mod.load_scene("env1"), PlannerConfig(contact="weld", algorithm="kpiece", time_limit=30.0).validate(), 0)
    assert row["solved"] and row["steps"] > 0 and row["planning_time_s"] < 30.0
    assert mod.summary([row], 30.0)["solved_share"] == 1.0


def test_every_benchmark_script_answers_help_without_running():
    """`--help` prints usage and exits 0 for every script, also those that take Hydra overrides
    (ablation_budget.py once composed "--help" as an override and failed)."""
    import subprocess
    import sys

    for script in sorted((ROOT / "benchmarks").glob("*.py")):
        out = subprocess.run([sys.executable, str(script), "--help"], capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, (script.name, out.stderr[-500:])
        assert out.stdout.strip(), script.name


def test_benchmark_scripts_answer_a_user_error_in_one_line_with_exit_2():
    """A missing --plan file or an unknown env is a user's error: one line naming it, exit 2, no traceback (as the
    `leaper` commands answer it); the iLQR scripts once printed a traceback for a missing plan."""
    import subprocess
    import sys

    cases = [(name, ["--plan", "/nonexistent/plan.npz"], "no plan at /nonexistent/plan.npz")
             for name in ("ilqr_gradient_check", "ilqr_time", "ilqr_feedback")]
    cases += [("ilqr_time", ["--env", "env9"], "env=env9: unknown option"),
              ("ablation_budget", ["train.bogus=1"], "train.bogus: unknown key"),
              ("segment_fidelity", ["/nonexistent/plan.npz"], "no plan at /nonexistent/plan.npz"),
              ("plan_quarters", ["/nonexistent/a", "/b", "/c"], "no /nonexistent/a/eval.json")]
    for name, args, message in cases:
        out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / f"{name}.py"), *args], capture_output=True,
                             text=True, timeout=120)
        assert out.returncode == 2, (name, args, out.stderr[-500:])
        assert out.stderr.strip().splitlines() == [f"{name}.py: error: " + out.stderr.split(": error: ", 1)[1].strip()], out.stderr
        assert message in out.stderr and "Traceback" not in out.stderr, out.stderr


def test_the_gradient_check_matches_central_differences_on_a_smooth_system():
    """ilqr_gradient_check.py's adjoint gradient is dJ/dU exactly where the dynamics are smooth (a damped
    pendulum-like nonlinear system), and its differences are one-sided at a control bound as MuJoCo clamps."""
    import numpy as np

    from leaper.control.ilqr import FunctionDynamics, QuadraticCost, rollout

    mod = _summary_module("ilqr_gradient_check")
    dt = 0.05
    step = lambda x, u, t: np.array([x[0] + dt * x[1], x[1] + dt * (-np.sin(x[0]) - 0.1 * x[1] + u[0])])
    lin = lambda x, u, t: (np.array([[1.0, dt], [-dt * np.cos(x[0]), 1 - 0.1 * dt]]), np.array([[0.0], [dt]]))
    dyn = FunctionDynamics(step, lin)
    T = 30
    cost = QuadraticCost(Q=np.eye(2), R=0.1 * np.eye(1), Q_f=10 * np.eye(2), x_ref=np.zeros((T + 1, 2)), u_ref=np.zeros((T, 1)))
    U = np.random.default_rng(0).uniform(-0.5, 0.5, (T, 1))
    U[7, 0] = 1.0  # at the bound
    x0 = np.array([1.0, 0.0])
    X = rollout(dyn, x0, U)
    g = mod.adjoint_gradient(dyn, cost, X, U)
    for t in (0, 7, 15, T - 1):
        fd = mod.cost_differences(dyn, cost, x0, U, t, 0, 1e-6, np.array([1.0]))
        assert abs(fd - g[t, 0]) <= 1e-4 * max(1.0, abs(g[t, 0])), (t, fd, g[t, 0])


def _episode(ep, success, final, closest, target=(0.5, 0.5), wall=1.0, fault=False):
    return {"episode": ep, "success": success, "fault": fault, "final_distance": final, "min_distance": closest,
            "start": [[0.5, 0.08, 0.0], [0.5, 0.2, 0.1 * ep], [0.3, 0.28, 0.3], [0.74, 0.6, -0.2]],
            "physics": {"mass": [0.5, 0.5, 0.5], "friction": [0.5, 0.5, wall, 0.5, 0.5, 0.5, 0.5]},
            "final": [[0.5, 0.1, 0.0], [*target, 0.0], [0.3, 0.28, 0.3], [0.74, 0.6, -0.2]]}


def _eval(path, episodes, seed=1000):
    path.write_text(json.dumps({"env": "env3", "controller": "policy", "episodes": len(episodes), "seed": seed,
                                "success_rate": sum(e["success"] for e in episodes) / len(episodes), "per_episode": episodes,
                                "settings": {"start": "S", "randomise": True, "obs_noise": False, "goal_radius": 0.05}}))
    return path


def test_failure_modes_tell_a_pass_through_a_near_miss_and_a_stall_apart(tmp_path):
    mod = _summary_module("failure_modes")
    f = _eval(tmp_path / "eval.json", [
        _episode(0, True, 0.01, 0.01),
        _episode(1, False, 0.08, 0.02),              # was in the disc, ended outside: left it
        _episode(2, False, 0.06, 0.055),             # never in, ends 1 cm outside: near miss
        _episode(3, False, 0.33, 0.31, (0.5, 0.33)),  # never within 0.2 m: stalled far (Env 3: below the wall)
        _episode(4, False, 0.15, 0.12, (0.99, 0.5)),  # the rest, ending against the rim (x = 0.99 of a 1 m table)
        _episode(5, False, 0.01, 0.01, fault=True),  # faulted: not a pass through the disc, whatever its distances
    ])
    out = mod.failure_modes(f)
    assert out["modes"] == {"fault": 1, "success": 1, "left_the_disc": 1, "near_miss": 1, "stalled_far": 1, "other": 1}
    assert out["failures_at_table_edge"] == 1 and out["stalled_far_final_target"] == [[0.5, 0.33]]


def test_failure_modes_refuse_an_evaluation_without_the_episode_fields_they_need(tmp_path):
    import pytest

    from leaper.errors import ArtifactError

    mod = _summary_module("failure_modes")
    old = [{k: v for k, v in _episode(0, True, 0.01, 0.01).items() if k != "final"}]
    with pytest.raises(ArtifactError, match="lack final"):
        mod.failure_modes(_eval(tmp_path / "old.json", old))


def test_failure_association_counts_each_shared_draw_once(tmp_path):
    mod = _summary_module("failure_modes")
    # Two evaluations of one seed share their 20 draws; the draws with a high wall friction stall in both.
    def episodes():
        return [_episode(k, k < 10, 0.01 if k < 10 else 0.33, 0.01 if k < 10 else 0.31, wall=0.5 + 0.1 * k) for k in range(20)]
    a, b = _eval(tmp_path / "a.json", episodes()), _eval(tmp_path / "b.json", episodes())
    out = mod.associate([a, b], "stalled_far")
    assert out["draws"] == 20 and out["episodes"] == 40 and out["draws_ever_in_mode"] == 10
    top = out["features"][0]
    assert top["feature"] in ("friction.wall0", "start.target.yaw") and top["rho"] > 0.8 and top["p_bh"] < 0.01
    assert {r["feature"] for r in out["features"]} == {"friction.wall0", "start.target.yaw"}  # the constant ones are left out
    wall = next(r for r in out["features"] if r["feature"] == "friction.wall0")
    assert wall["share_by_quarter"] == [0.0, 0.0, 1.0, 1.0] and wall["quarter_edges"] == [0.9, 1.4, 1.9]  # 5 draws each
    # the same 10 draws stall in both: 10 draws in neither, 10 in both, where independence expects 5 / 10 / 5
    assert out["draws_by_evals_in_mode"] == [10, 0, 10] and out["expected_if_independent"] == [5.0, 10.0, 5.0]


def test_open_loop_quarters_count_as_the_results_tables():
    quarters = _summary_module("open_loop_tails").quarters
    # 106 states: quarters of 26, 27, 26, 27 states (state i in quarter ceil(4 (i + 1) / n) - 1)
    values = [0] * 26 + [1] * 27 + [0] * 26 + [1] * 27
    assert quarters(values) == [0.0, 1.0, 0.0, 1.0]
    assert quarters([1, 0, 1, 0]) == [1.0, 0.0, 1.0, 0.0]


def test_open_loop_spearman_takes_its_p_value_from_permutations():
    spearman = _summary_module("open_loop_tails").spearman
    out = spearman([0.1, 0.2, 0.3, 0.4, 0.5, 0.6], [0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    # 6 plans: all 720 pairings are enumerated; only the identity and its reverse are as extreme
    assert out["rho"] == 1.0 and abs(out["p_permutation"] - 2 / 720) < 1e-4
    tied = spearman([0.7, 0.3, 0.25, 0.2, 0.15, 0.12, 0.09, 0.08, 0.08], [0.81, 0.5, 0.26, 0, 0, 0, 0.31, 0, 0])
    assert tied["p_permutation"] > tied["p_t_approximation"]  # the nine Env 3 plans: 0.056 against 0.046


def test_segment_fidelity_measures_each_segment_from_its_knot_against_the_next(scene1):
    """A plan recorded in MuJoCo ends each segment at its next knot; the same plan with the hand's path 15 cm beside
    the target's moves no cube, so each segment's error is exactly how far the plan moved the target."""
    import numpy as np

    from leaper.learning.scripted import scripted_push_plan
    from leaper.planning.plan import Plan
    from leaper.scene import HAND, TARGET

    mod = _summary_module("segment_fidelity")
    plan = scripted_push_plan(scene1)
    segs = mod.segment_errors(scene1, plan)
    valid = set(plan.reset_state_ids(scene1))
    assert [s["segment"] for s in segs] == [i for i in sorted(valid) if i + 1 in valid]
    assert sum(s["target_moved_m"] > 0.001 for s in segs) > len(segs) / 2
    assert max(s["target_error_m"] for s in segs) < 0.01
    side = np.array([-1.0, 1.0]) * (scene1.goal - scene1.x_I[TARGET, :2])[::-1]
    states = plan.states.copy()
    states[:, HAND, :2] += 0.15 * side / np.linalg.norm(side)
    aside = mod.segment_errors(scene1, Plan(states=states, controls=plan.controls, durations=plan.durations,
                                            meta=dict(plan.meta)))
    assert aside and all(abs(s["target_error_m"] - s["target_moved_m"]) < 1e-3 for s in aside)
    assert max(s["target_error_m"] for s in aside) > 0.005


def test_plan_quarters_measure_the_first_pushes_and_rank_them_against_success_from_S():
    import numpy as np

    mod = _summary_module("plan_quarters")
    # 8 steps, quarter = 2: the hand waits one step, then pushes the target 0.1 m up in each step; a cube moves 0.05 m
    steps = []
    for t in range(8):
        target_y = 0.2 + 0.1 * max(t - 1, 0)
        steps.append([[0.5, target_y - 0.06, 0.0], [0.5, target_y, 0.0], [0.1 + 0.05 * min(t, 1), 0.8, 0.0], [0.9, 0.8, 0.0]])
    out = mod.first_quarter_features(np.array(steps))
    assert out["steps_before_target_moves"] == 1
    assert out["target_path_m"] == out["target_displacement_m"] == 0.1  # states 0 -> 2: one still step, one push
    assert out["pull_steps"] == 0 and out["target_rotation_rad"] == 0.0 and out["other_cubes_path_m"] == 0.05
    assert out["hand_path_m"] == 0.1  # it follows the target
    assert mod.rank_correlation([0.1, 0.5, 0.9], [0.2, 0.3, 0.8])["rho"] == 1.0
    assert mod.rank_correlation([0.0, 0.0, 0.0], [0.2, 0.3, 0.8]) is None  # a constant input has no rank correlation


def test_plan_quarters_count_learners_on_one_plan_once_for_the_plan_features():
    mod = _summary_module("plan_quarters")
    features = lambda pulls: {"pull_steps": pulls}  # noqa: E731
    run = lambda plan, pulls, s, q: {"plan": plan, "plan_states": 100, "success_from_S": s,  # noqa: E731
                                     "success_by_plan_quarter": [q, 0.9, 0.9, 0.9], "first_quarter": features(pulls)}
    # plan "a" has three learners: counted once per run for S against the quarters, once as a plan for its features
    runs = [run("a", 0, 0.9, 0.9), run("a", 0, 0.7, 0.8), run("a", 0, 0.8, 0.7), run("b", 5, 0.3, 0.4), run("c", 9, 0.1, 0.2)]
    out = mod.correlations(runs)
    assert out["distinct_plans"] == 3
    assert out["success_from_S_vs_quarter"][0]["rho"] == 0.9  # five runs: ranks 5 3 4 2 1 against 5 4 3 2 1
    assert out["feature_vs_first_quarter_success"]["pull_steps"]["rho"] == -1.0  # plans a, b, c: 0.8, 0.4, 0.2
    assert out["success_from_S_vs_quarter"][1] is None  # a constant quarter has no rank correlation
