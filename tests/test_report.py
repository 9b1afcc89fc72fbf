"""`leaper report` on run folders laid out as the commands write them (the layout docs/commands/train.md, eval.md and plan.md describe)."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
import yaml

from leaper.analysis import aggregate as agg
from leaper.analysis.report import compose_report
from leaper.analysis.runs import find_runs


def make_run(folder, command, config, files, status="completed", **info):
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "config.yaml").write_text(yaml.safe_dump(config))
    (folder / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([f"seed={config.get('seed')}"]))  # as Hydra records them
    (folder / "run.json").write_text(json.dumps({"command": command, "status": status, **info}))
    for name, text in files.items():
        (folder / name).write_text(text)


def metrics_csv(successes):
    rows = ["episodes,env_steps,updates,wall_s,success_rate"]
    rows += [f"{100 * (k + 1)},{5000 * (k + 1)},{2000 * (k + 1)},{10.0 * k},{s}" for k, s in enumerate(successes)]
    return "\n".join(rows) + "\n"


def eval_json(env, controller, rate, n=100):
    return json.dumps({"controller": controller, "env": env, "episodes": n, "success_rate": rate, "ci90_low": 0, "ci90_high": 1,
                       "settings": {"randomise": True, "obs_noise": False, "action_delay": 0}})


@pytest.fixture
def sweep(tmp_path):
    root = tmp_path / "sweep"
    curves = {  # (alpha, seed) -> success per 100 episodes
        (0.0, 0): [0.0, 0.1, 0.5, 0.85], (0.0, 1): [0.0, 0.0, 0.3, 0.6],
        (0.5, 0): [0.2, 0.9, 0.95, 1.0], (0.5, 1): [0.1, 0.7, 0.85, 1.0],
    }
    for k, ((alpha, seed), succ) in enumerate(curves.items()):
        cfg = {"env": {"name": "env1"}, "reset": {"alpha": alpha, "plan": None}, "planner": {"contact": "quasistatic"}, "seed": seed,
               "train": {"episodes": 400, "num_envs": 4, "updates_per_cycle": 40, "eval_every": 100, "eval_episodes": 20,
                         "final_eval_episodes": 100}}
        make_run(root / f"{k}_alpha={alpha},seed={seed}", "train", cfg,
                 {"metrics.csv": metrics_csv(succ), "eval.json": eval_json("env1", "policy", succ[-1])},
                 wall_s=60.0 * (1 + seed), machine={"host": "box", "cpus": 2, "processor": "x86_64"})
    cfg = {"env": {"name": "env1"}, "reset": {"alpha": 0.5}, "planner": {"contact": "weld"}, "seed": 0,
           "train": {"episodes": 400, "num_envs": 4, "updates_per_cycle": 40}}
    make_run(root / "4_weld", "train", cfg, {"metrics.csv": metrics_csv([0.0, 0.8, 0.9, 0.95]), "eval.json": eval_json("env1", "policy", 0.95)})
    make_run(root / "5_killed", "train", cfg, {"metrics.csv": metrics_csv([0.1])}, status="running")
    for k, (ctrl, rate) in enumerate([("open_loop", 0.1), ("ilqr", 0.5), ("policy", 0.97)]):
        make_run(tmp_path / "evals" / str(k), "eval", {"env": {"name": "env1"}, "controller": {"name": ctrl},  # as Hydra saves it:
                 "eval": {"episodes": 100, "randomise": "${env.randomisation.enabled}", "obs_noise": "${env.obs_noise.enabled}"}},
                 {"eval.json": eval_json("env1", ctrl, rate)})
    # a diagnostic from plan states (eval.start=plan): not the paper's test from S, kept out of its table
    make_run(tmp_path / "evals" / "from_plan", "eval", {"env": {"name": "env1"}, "controller": {"name": "policy"}, "eval": {"start": "plan"}},
             {"eval.json": eval_json("env1", "policy", 0.0)})
    for k, t in enumerate([0.5, 1.0, 2.0]):
        make_run(tmp_path / "plans" / str(k), "plan", {"env": {"name": "env1"}, "planner": {"contact": "weld"}},
                 {"plan.json": json.dumps({"env": "env1", "contact": "weld", "planning_time_s": t, "solved": True, "length": 30}),
                  "plan.npz": ""})
    make_run(tmp_path / "plans" / "3", "plan", {"env": {"name": "env1"}, "planner": {"contact": "weld", "time_limit": 60.0}}, {},
             status="failed", error_type="PlanningFailed")  # ran out of time: a result, written without a plan
    return tmp_path


def test_runs_are_classified_from_their_config(sweep):
    runs = find_runs([sweep])
    methods = sorted(r.method for r in runs if r.command == "train")
    assert methods == ["HER", "HER", "QS LeaPER", "QS LeaPER", "Weld LeaPER", "Weld LeaPER"]
    killed = [r for r in runs if not r.ok]
    assert len(killed) == 1 and "status running" in killed[0].problems and "missing eval.json" in killed[0].problems


def test_runs_of_different_settings_are_labelled_apart_and_never_averaged(tmp_path):
    def train_run(name, alpha, seed, plan=None, **agent):
        cfg = {"env": {"name": "env2"}, "reset": {"alpha": alpha, "plan": plan}, "seed": seed,
               "planner": {"contact": "quasistatic", "attempts": 12 if alpha == 0 else 1},  # HER plans nothing: ignored
               "train": {"episodes": 200 + seed, "torch_threads": seed + 1}, "agent": {"action_l2": 1.0, "batch_size": 256, **agent}}
        files = {"metrics.csv": metrics_csv([0.1 * seed, 0.2]), "eval.json": eval_json("env2", "policy", 0.2)}
        if plan:
            files["plan.json"] = json.dumps({"steps": 53})
        make_run(tmp_path / name, "train", cfg, files)

    train_run("a", 0.5, 0)
    train_run("b", 0.5, 1)  # another seed, budget and thread count: the same method
    train_run("c", 0.5, 0, plan="/plans/x/plan.npz", action_l2=0.05)
    train_run("d", 0.0, 0, action_l2=0.05)
    make_run(tmp_path / "e", "train", {"env": {"name": "env2"}, "reset": {"alpha": 0.5, "plan": None}, "seed": 2},  # an older run's config
             {"metrics.csv": metrics_csv([0.0, 0.1]), "eval.json": eval_json("env2", "policy", 0.1)})
    methods = {r.path.name: r.method for r in find_runs([tmp_path])}
    assert methods == {"a": "QS LeaPER [agent.action_l2=1.0, reset.plan=planner]", "b": "QS LeaPER [agent.action_l2=1.0, reset.plan=planner]",
                       # e predates agent.*: runs at today's default (0.05) are not labelled with it, others are
                       "c": "QS LeaPER [reset.plan=53 steps]", "d": "HER", "e": "QS LeaPER [reset.plan=planner]"}
    curves = {c.method: c.seeds for c in agg.learning_curves(find_runs([tmp_path]))}
    assert curves["QS LeaPER [agent.action_l2=1.0, reset.plan=planner]"] == 2 and len(curves) == 4


def test_aggregates(sweep):
    train = [r for r in find_runs([sweep]) if r.command == "train" and r.ok]
    curves = {c.method: c for c in agg.learning_curves(train)}
    np.testing.assert_allclose(curves["QS LeaPER"].mean, [0.15, 0.8, 0.9, 1.0])
    assert curves["QS LeaPER"].seeds == 2 and np.all(curves["QS LeaPER"].low <= curves["QS LeaPER"].mean)
    eps = {r.method: r.per_seed for r in agg.episodes_to_threshold(train, 0.8)}
    assert eps["QS LeaPER"] == [200.0, 300.0]
    assert eps["HER"] == [400.0, float("inf")]  # one seed never reached 80 %: reported, not dropped
    budgets = {r.method: r.budget for r in agg.episodes_to_threshold(train, 0.8)}
    assert budgets["HER"] == 400.0  # "not reached" means: not within the 400 episodes these runs trained


def test_report_cli_writes_figures_and_every_run(sweep):
    r = subprocess.run([sys.executable, "-m", "leaper.cli.main", "report", str(sweep)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = sweep / "report"
    md = (out / "report.md").read_text()
    for f in ("learning_curves.png", "learning_curves.svg", "episodes_to_80.png", "episodes_to_80.svg"):
        assert (out / f).stat().st_size > 1000
    listing = md.split("## Runs")[1]
    assert listing.count("`leaper train seed=") == 6 and listing.count("`leaper eval seed=") == 4
    assert listing.count("`leaper plan seed=") == 4
    table_row = next(line for line in md.splitlines() if line.startswith("| env1 | 0.10 ["))
    assert "| 0.97 [" in table_row  # the policy cell pools only the runs from S
    assert "Not in the tables: 1 eval runs with `eval.start=plan`" in md and "from_plan" in md
    assert "5_killed" in md.split("## Incomplete runs")[1]
    assert "| env1 | 0.10 [" in md  # open-loop column of the controller table
    assert "| env1 | weld | 4 | 75% | 1.50 |" in md  # the unsolved trial counts at its time limit
    assert "plans/3" not in md.split("## Incomplete runs")[1].split("## Runs")[0]
    assert "| env1 | HER | 2 | 1 | 400 |" in md and "400 (seed 0), not reached (seed 1) |" in md  # seed order, not sorted values
    # every aggregate states what it is made of: seeds, budget, schedule, evaluation protocol, wall time, machine
    assert "| env1 | QS LeaPER | 0, 1 | 400 | 0.5 | 1-step, 16-d | 4 x 40 | 100 / 20 | 100 | 1.5 (1.0-2.0) |" in md
    assert "box (2 CPUs, x86_64)" in md and "not recorded for" in md
    assert "| env1 | ilqr | 1 | 100 | — | True | False | 0 |" in md  # the evaluation's settings as run, not `${...}`


def test_without_rliable_the_report_keeps_the_mean_final_success_and_says_how_to_add_the_iqm(sweep, monkeypatch):
    """rliable is the optional `analysis` extra: a base install's `leaper report` must still write every table."""
    with_iqm = compose_report([sweep]).markdown
    monkeypatch.setitem(sys.modules, "rliable", None)  # `from rliable import ...` now raises ModuleNotFoundError
    text = compose_report([sweep]).markdown
    assert "| env1 | QS LeaPER | 2 | 1.00 | 1.00 | [" in with_iqm and "| env1 | QS LeaPER | 2 | 1.00 | — | — |" in text
    assert "rliable is not installed" in text and "rliable is not installed" not in with_iqm
    assert text.count("\n| env1 |") == with_iqm.count("\n| env1 |")  # the same rows, only the IQM cells blank



def test_iqm_is_the_mean_of_the_middle_half_of_the_seeds_final_successes():
    pytest.importorskip("rliable")
    iqm = agg.iqm_by_method({("env2", "HER"): [0.0, 0.5, 0.6, 1.0], ("env2", "QS LeaPER"): [0.9] * 4})
    point, lo, hi = iqm[("env2", "HER")]
    assert point == pytest.approx(0.55) and lo <= point <= hi  # the lowest and highest quarter (0.0, 1.0) trimmed
    assert iqm[("env2", "QS LeaPER")] == pytest.approx((0.9, 0.9, 0.9))  # equal seeds: no spread to bootstrap


def test_a_broken_rliable_install_is_not_reported_as_a_missing_one(sweep, monkeypatch):
    """Only rliable itself missing blanks the IQM cells; a dependency of an installed rliable failing must surface."""
    def broken(*args, **kwargs):
        raise ModuleNotFoundError("No module named 'arch'", name="arch")

    monkeypatch.setattr(agg, "iqm_by_method", broken)
    with pytest.raises(ModuleNotFoundError, match="arch"):
        compose_report([sweep])

def test_report_of_nothing_is_an_error(tmp_path):
    r = subprocess.run([sys.executable, "-m", "leaper.cli.main", "report", str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "no run folders" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "report").exists()


def test_the_plan_frontier_is_reported_for_runs_that_record_it(tmp_path):
    """Runs with plan_frontier in metrics.csv get the frontier figure and its last value per method."""
    from leaper.cli.report import build_report

    for mode, fronts in (("uniform", [100, 95, 90]), ("frontier", [100, 70, 40])):
        for seed in (0, 1):
            # The frontier runs count learned states in metrics.csv (plan_learned = 120 - frontier); the uniform
            # runs predate that column, so the report counts them from plan_states.csv (100 - frontier).
            learned = mode == "frontier"
            rows = ["episodes,env_steps,updates,wall_s,success_rate,plan_frontier,plan_states" + ",plan_learned" * learned]
            rows += [f"{100 * k},{100 * k},{100 * k},{k},0.0,{f - 10 * seed},100" + f",{120 - f + 10 * seed}" * learned
                     for k, f in enumerate(fronts)]
            states = ["episodes,state,success_estimate,probability,started"]
            states += [f"{100 * k},{i},{0.9 if i >= f - 10 * seed else 0.1},0.01,1" for k, f in enumerate(fronts) for i in range(100)]
            cfg = {"env": {"name": "env3"}, "reset": {"alpha": 0.5, "plan": None, "plan_sampling": mode}, "seed": seed}
            make_run(tmp_path / mode / str(seed), "train", cfg,
                     {"metrics.csv": "\n".join(rows) + "\n", "eval.json": eval_json("env3", "policy", 0.0),
                      **({} if learned else {"plan_states.csv": "\n".join(states) + "\n"})})
    curves = {c.method: c for c in agg.learning_curves(find_runs([tmp_path]), "plan_frontier_fraction")}
    assert set(curves) == {"QS LeaPER [reset.plan_sampling=frontier]", "QS LeaPER [reset.plan_sampling=uniform]"}
    np.testing.assert_allclose(curves["QS LeaPER [reset.plan_sampling=frontier]"].mean, [0.95, 0.65, 0.35])
    text = build_report([tmp_path], tmp_path / "report")[0].read_text()
    assert "## Plan-state frontier" in text and (tmp_path / "report" / "plan_frontier.png").is_file()
    assert "| env3 | QS LeaPER [reset.plan_sampling=frontier] | 2 | 200 | 0.35 | 0.85 |" in text
    assert "| env3 | QS LeaPER [reset.plan_sampling=uniform] | 2 | 200 | 0.85 | 0.15 |" in text


def test_a_resumed_run_is_reported_with_the_episodes_and_training_time_it_really_had(tmp_path):
    """train.resume=true train.episodes=N keeps the original .hydra/config.yaml (5000 episodes), and its
    run.json times only the last attempt: the settings table reads metrics.csv instead."""
    from leaper.cli.report import build_report

    cfg = {"env": {"name": "env1"}, "reset": {"alpha": 0.5, "plan": None}, "seed": 0,
           "train": {"episodes": 5000, "num_envs": 2, "updates_per_cycle": 40, "eval_every": 100, "eval_episodes": 20,
                     "final_eval_episodes": 100}}
    rows = "episodes,env_steps,updates,wall_s,success_rate\n0,0,0,0.0,0.0\n100,5000,2000,600.0,0.1\n200,10000,4000,1200.0,0.2\n"
    make_run(tmp_path / "run", "train", cfg, {"metrics.csv": rows, "eval.json": eval_json("env1", "policy", 0.2)}, wall_s=30.0)
    (tmp_path / "run" / ".hydra" / "resume-1").mkdir()
    (tmp_path / "run" / ".hydra" / "resume-1" / "overrides.yaml").write_text(yaml.safe_dump(["train.resume=true", "train.episodes=200"]))
    text = build_report([tmp_path], tmp_path / "report")[0].read_text()
    assert "| env1 | QS LeaPER | 0 | 200 | 0.5 | 1-step, 16-d | 2 x 40 | 100 / 20 | 100 | 20.0 (20.0-20.0) |" in text
    assert "`leaper train seed=0; then leaper train train.resume=true train.episodes=200` |" in text  # how to repeat it


def test_the_headline_table_is_written_into_a_markdown_file_between_its_markers(sweep):
    readme = sweep / "README.md"
    readme.write_text("# Mine\n\nintro\n<!-- leaper report headline: old -->\n| stale | table |\n<!-- end leaper report headline -->\n\nrest\n")
    r = subprocess.run([sys.executable, "-m", "leaper.cli.main", "report", str(sweep), "--into", str(readme)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    text = readme.read_text()
    assert text.startswith("# Mine\n\nintro\n<!-- leaper report headline: made by `leaper report ") and text.endswith(
        "<!-- end leaper report headline -->\n\nrest\n")
    assert "stale" not in text and f"--into {readme}`" in text
    row = next(line for line in text.splitlines() if line.startswith("| env1 |"))
    # HER: 2 seeds (0.85, 0.60): their mean with a t-interval; Weld: 1 of the env's 2 seeds, its own Wilson interval
    assert row.startswith("| env1 | 400 | 0, 1 | — | 0.72 [0.00, 1.00] (mean of 2 seeds) | 1.00 [1.00, 1.00] (mean of 2 seeds) |")
    assert "| 0.95 [0.90, 0.98] (seed 0) |" in row
    assert "| 400 (1 of 2 seeds reached) / 200 / 200 | 1.00; 80 % within 1000 |" in row
    assert row in (sweep / "report" / "report.md").read_text()  # the same table as the report's headline


def test_a_file_without_a_headline_block_is_refused_before_anything_is_written(sweep):
    notes = sweep / "notes.md"
    notes.write_text("no markers here\n")
    r = subprocess.run([sys.executable, "-m", "leaper.cli.main", "report", str(sweep), "--into", str(notes)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "headline block" in r.stderr
    assert notes.read_text() == "no markers here\n" and not (sweep / "report").exists()


def test_where_the_plan_came_from_names_a_variant_only_within_a_method(tmp_path):
    def lea(name, contact, plan=None):
        cfg = {"env": {"name": "env2"}, "reset": {"alpha": 0.5, "plan": plan}, "planner": {"contact": contact}, "seed": 0}
        files = {"metrics.csv": metrics_csv([0.5]), "eval.json": eval_json("env2", "policy", 0.5)}
        if plan:
            files["plan.json"] = json.dumps({"steps": 134, "contact": contact})
        make_run(tmp_path / name, "train", cfg, files)

    lea("qs", "quasistatic", plan="/plans/qs/plan.npz")  # QS given its plan, Weld planning its own: each method has one source
    lea("weld", "weld")
    assert {r.path.name: r.method for r in find_runs([tmp_path])} == {"qs": "QS LeaPER", "weld": "Weld LeaPER"}
    lea("qs_own", "quasistatic")  # a QS run that planned its own: now QS runs differ in it
    methods = {r.path.name: r.method for r in find_runs([tmp_path])}
    assert methods["qs"] == "QS LeaPER [reset.plan=134 steps]" and methods["qs_own"] == "QS LeaPER [reset.plan=planner]"
    assert methods["weld"] == "Weld LeaPER"


def test_a_run_given_the_plan_it_would_have_planned_pools_with_runs_that_planned_their_own(tmp_path):
    """Seed 0 given `leaper plan seed=0`'s plan by path follows the protocol of seed 1, which planned its own (one
    curve, one mean); a plan of another seed, env, contact model or planner setting stays a variant of its own."""
    planner = {"contact": "quasistatic", "algorithm": "rrt", "attempts": 1, "time_limit": 60.0}

    def lea(name, seed, plan_meta=None, run_planner=planner):
        cfg = {"env": {"name": "env2"}, "reset": {"alpha": 0.5, "plan": None if plan_meta is None else "/plans/p/plan.npz"},
               "planner": run_planner, "seed": seed}
        files = {"metrics.csv": metrics_csv([0.5]), "eval.json": eval_json("env2", "policy", 0.5)}
        meta = {"env": "env2", "contact": "quasistatic", "seed": seed, "steps": 134, "planner": {**planner, "time_limit": 300.0}}
        files["plan.json"] = json.dumps({**meta, **(plan_meta or {})})  # a train run keeps the plan.json of the plan it used
        make_run(tmp_path / name, "train", cfg, files)

    lea("own_s1", 1)
    lea("given_s0", 0, {})  # its own seed and settings; only the (inert) time limit differs
    lea("other_seed", 0, {"seed": 3})
    lea("other_env", 0, {"env": "env1"})
    lea("other_setting", 0, {"planner": {**planner, "attempts": 8}})
    lea("other_contact", 0, {"planner": {**planner, "contact": "weld"}, "contact": "quasistatic"})
    # a newer run (its config has planner.rim, at the default) given a plan made before planner.rim existed
    lea("given_older_plan", 0, {}, {**planner, "rim": False})
    methods = {r.path.name: r.method for r in find_runs([tmp_path])}
    assert methods["own_s1"] == methods["given_s0"] == methods["given_older_plan"] == "QS LeaPER [reset.plan=planner]"
    assert {methods[k] for k in ("other_seed", "other_env", "other_setting", "other_contact")} == {"QS LeaPER [reset.plan=134 steps]"}


def test_a_run_that_sets_a_key_older_runs_lack_is_told_apart_from_them(tmp_path):
    """Runs from before agent.n_step existed behaved as n_step=1: a new n_step=1 run joins them, n_step=3 does not."""
    def her(name, **agent):
        cfg = {"env": {"name": "env1"}, "reset": {"alpha": 0.0}, "seed": 0, "agent": {"action_l2": 0.05, **agent}}
        make_run(tmp_path / name, "train", cfg, {"metrics.csv": metrics_csv([0.5]), "eval.json": eval_json("env1", "policy", 0.5)})

    her("old")
    her("new_default", n_step=1)
    her("new_n3", n_step=3)
    methods = {r.path.name: r.method for r in find_runs([tmp_path])}
    assert methods == {"old": "HER", "new_default": "HER", "new_n3": "HER [agent.n_step=3]"}


def test_the_settings_table_names_each_envs_learner_so_a_scenes_own_learner_is_visible(tmp_path):
    """Env 3's scene trains with 5-step returns and velocities, the other envs with the paper's learner: one headline table
    holds both, so the settings table says per env which (runs from before the keys existed are the paper's)."""
    from leaper.analysis.report import settings_lines

    def run(name, env, agent, obs_velocities):
        cfg = {"env": {"name": env, **obs_velocities}, "reset": {"alpha": 0.0}, "seed": 0, "agent": agent}
        make_run(tmp_path / name, "train", cfg, {"metrics.csv": metrics_csv([0.5]), "eval.json": eval_json(env, "policy", 0.5)})

    run("old", "env1", {"action_l2": 0.05}, {})
    run("env3", "env3", {"n_step": 5}, {"obs_velocities": True})
    rows = {ln.split(" | ")[0]: ln for ln in settings_lines(find_runs([tmp_path]), []) if ln.startswith("| env")}
    assert " | 0.0 | 1-step, 16-d | " in rows["| env1"] and " | 0.0 | 5-step, 28-d | " in rows["| env3"]


def test_into_refuses_before_writing_when_there_is_no_table_or_a_file_cannot_be_written(sweep, tmp_path):
    evals_only = sweep / "evals"
    readme = tmp_path / "README.md"
    block = "<!-- leaper report headline -->\n<!-- end leaper report headline -->\n"
    readme.write_text(block)
    r = subprocess.run([sys.executable, "-m", "leaper.cli.main", "report", str(evals_only), "--into", str(readme)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "no completed train runs" in r.stderr and not (evals_only / "report").exists()
    other = tmp_path / "other"
    other.mkdir()
    (other / "x.md").write_text(block)
    (other / ".x.md.leaper-report.tmp").mkdir()  # where its new text would be written: a folder, so the write fails
    r = subprocess.run([sys.executable, "-m", "leaper.cli.main", "report", str(sweep), "--into", str(readme),
                        "--into", str(other / "x.md")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "cannot read or write" in r.stderr
    assert readme.read_text() == block and (other / "x.md").read_text() == block  # the first file was not rewritten either
    assert not list(tmp_path.glob(".*.leaper-report.tmp"))  # the first file's new text was not left behind


def test_evaluations_of_other_settings_are_never_pooled_into_one_cell(tmp_path):
    def eval_run(name, ctrl, successes, n, seed=1000, first=0, checkpoint=None, **settings):
        controller = {"name": ctrl, "iterations": 30, "replan_every": 0, "window": 15, "tracking_gain": 0.5}
        controller.update({k: v for k, v in settings.items() if k in controller})
        ev = {"episodes": n, "first_episode": first, "num_envs": 20, "start": "S", "randomise": "${env.randomisation.enabled}",
              "action_delay": settings.get("action_delay", 0)}
        cfg = {"env": {"name": "env1"}, "controller": controller, "eval": ev, "seed": seed, "checkpoint": checkpoint,
               "plan": "plans/env1/plan.npz" if ctrl != "policy" else None, "planner": {"attempts": 1}}
        result = json.loads(eval_json("env1", ctrl, successes / n, n))
        result["settings"]["action_delay"] = ev["action_delay"]
        make_run(tmp_path / name, "eval", cfg, {"eval.json": json.dumps(result)})

    eval_run("ilqr_a", "ilqr", 2, 50)
    eval_run("ilqr_b", "ilqr", 0, 50, first=50)  # the other shard of the same evaluation: pooled
    eval_run("ilqr_rh_a", "ilqr", 30, 50, replan_every=5, window=61)
    eval_run("ilqr_rh_b", "ilqr", 26, 50, replan_every=5, window=61, first=50, seed=7)
    eval_run("pol_s0", "policy", 91, 100, checkpoint="runs/s0")
    eval_run("pol_s1", "policy", 89, 100, checkpoint="runs/s1")  # another training seed's policy: the same cell
    eval_run("pol_delay", "policy", 40, 100, checkpoint="runs/s0", action_delay=2)
    runs = find_runs([tmp_path])
    methods = {r.path.name: r.method for r in runs}
    assert methods["ilqr_a"] == methods["ilqr_b"] == "ilqr [controller.replan_every=0, controller.window=15]"
    assert methods["ilqr_rh_a"] == methods["ilqr_rh_b"] == "ilqr [controller.replan_every=5, controller.window=61]"
    assert methods["pol_s0"] == methods["pol_s1"] == "policy [eval.action_delay=0]"
    assert methods["pol_delay"] == "policy [eval.action_delay=2]"
    cells = agg.success_table(runs)
    assert (cells[("env1", "ilqr [controller.replan_every=5, controller.window=61]")].successes,
            cells[("env1", "ilqr [controller.replan_every=5, controller.window=61]")].episodes) == (56, 100)
    assert cells[("env1", "policy [eval.action_delay=0]")].episodes == 200 and len(cells) == 4

    md = compose_report([tmp_path]).markdown
    row = next(line for line in md.splitlines() if line.startswith("| env1 | — (paper 0.00) | 0.02 ["))
    assert ("0.02 [0.01, 0.06], n=100 (replan_every=0, window=15); 0.56 [0.48, 0.64], n=100 (replan_every=5, window=61) (paper 0.78)"
            in row)
    assert "0.90 [0.86, 0.93], n=200 (action_delay=0); 0.40 [0.32, 0.48], n=100 (action_delay=2) (paper 1.00)" in row


def test_a_setting_that_varies_only_within_another_method_does_not_label_runs_at_its_default(tmp_path):
    """QS runs with uniform and frontier plan sampling beside one Weld run at the default (the Env 2 headline): the
    QS runs are told apart, the Weld run stays plain "Weld LeaPER"; a run away from a default is always labelled."""
    def lea(name, contact, sampling, l2=0.05):
        cfg = {"env": {"name": "env2"}, "reset": {"alpha": 0.5, "plan": None, "plan_sampling": sampling},
               "planner": {"contact": contact}, "agent": {"action_l2": l2}, "seed": 0}
        make_run(tmp_path / name, "train", cfg, {"metrics.csv": metrics_csv([0.5]), "eval.json": eval_json("env2", "policy", 0.5)})

    lea("qs_uniform", "quasistatic", "uniform")
    lea("qs_frontier", "quasistatic", "frontier")
    lea("weld", "weld", "uniform")
    methods = {r.path.name: r.method for r in find_runs([tmp_path])}
    assert methods == {"qs_uniform": "QS LeaPER [reset.plan_sampling=uniform]", "qs_frontier": "QS LeaPER [reset.plan_sampling=frontier]",
                       "weld": "Weld LeaPER"}
    lea("weld_frontier", "weld", "frontier", l2=1.0)  # now Weld runs differ in both settings, QS runs in one
    methods = {r.path.name: r.method for r in find_runs([tmp_path])}
    assert methods["weld"] == "Weld LeaPER [agent.action_l2=0.05, reset.plan_sampling=uniform]"
    assert methods["weld_frontier"] == "Weld LeaPER [agent.action_l2=1.0, reset.plan_sampling=frontier]"
    assert methods["qs_uniform"] == "QS LeaPER [reset.plan_sampling=uniform]"  # at the l2 default, its method all at it


def test_by_plan_groups_learners_of_one_plan_however_each_got_it(tmp_path):
    """A plan-swap study: seeds 0 and 1 each plan their own plan, and each also trains from the other's (reset.plan).
    By settings the own-plan runs form one group; --by-plan gives one group per plan, both learner seeds in each."""
    from leaper.cli.report import main as report_main
    from leaper.planning.plan import Plan

    def a_plan(steps, shift):
        states = np.zeros((steps + 1, 4, 3))
        states[:, 1, 0] = np.linspace(0.1, 0.5, steps + 1) + shift
        return Plan(states, np.zeros((steps, 3)), np.full(steps, 0.1), {"env": "env3", "contact": "quasistatic", "steps": steps})

    plans = {0: a_plan(40, 0.0), 1: a_plan(60, 0.01)}
    final = {(0, 0): 0.5, (1, 0): 0.3, (0, 1): 0.0, (1, 1): 0.1}  # (learner seed, plan seed) -> final success
    for (seed, of), rate in final.items():
        folder = tmp_path / f"s{seed}_plan{of}"
        given = None if seed == of else str(tmp_path / f"s{of}_plan{of}" / "plan.npz")
        cfg = {"env": {"name": "env3"}, "reset": {"alpha": 0.5, "plan": given}, "planner": {"contact": "quasistatic"}, "seed": seed}
        make_run(folder, "train", cfg, {"metrics.csv": metrics_csv([0.0, rate]), "eval.json": eval_json("env3", "policy", rate)})
        Plan(plans[of].states, plans[of].controls, plans[of].durations, dict(plans[of].meta)).save(folder)  # a copy, saved again

    by_settings = {c.method: c.seeds for c in agg.learning_curves(find_runs([tmp_path]))}
    assert by_settings["QS LeaPER [reset.plan=planner]"] == 2  # the own-plan runs: one group though their plans differ
    curves = {c.method: c for c in agg.learning_curves(find_runs([tmp_path], by_plan=True))}
    assert len(curves) == 2 and all(c.seeds == 2 for c in curves.values())
    (forty,) = [c for m, c in curves.items() if "reset.plan=40 steps #" in m]
    (sixty,) = [c for m, c in curves.items() if "reset.plan=60 steps #" in m]
    np.testing.assert_allclose([forty.mean[-1], sixty.mean[-1]], [0.4, 0.05])
    # HER has no plan; a LeaPER run without the plan.npz it trained from cannot be grouped and is listed as incomplete
    make_run(tmp_path / "her", "train", {"env": {"name": "env3"}, "reset": {"alpha": 0.0}, "seed": 0},
             {"metrics.csv": metrics_csv([0.0, 0.2]), "eval.json": eval_json("env3", "policy", 0.2)})
    make_run(tmp_path / "no_plan", "train", {"env": {"name": "env3"}, "reset": {"alpha": 0.5, "plan": None}, "seed": 2},
             {"metrics.csv": metrics_csv([0.0, 0.9]), "eval.json": eval_json("env3", "policy", 0.9)})
    runs = {r.path.name: r for r in find_runs([tmp_path], by_plan=True)}
    assert runs["her"].ok and runs["her"].method == "HER"
    assert not runs["no_plan"].ok and "missing plan.npz" in runs["no_plan"].problems[0]
    assert {c.method: c.seeds for c in agg.learning_curves([r for r in runs.values() if r.ok])} == {
        "HER": 1, **{m: 2 for m in curves}}
    report_main([str(tmp_path), "--by-plan", "--out", str(tmp_path / "report")])
    assert "QS LeaPER [reset.plan=40 steps #" in (tmp_path / "report" / "report.md").read_text()


def test_final_evaluations_on_the_same_draws_are_compared_pairwise_and_others_are_not(tmp_path):
    """Runs of one env and seed whose final evaluations ran the same episodes get the paired count and exact McNemar p;
    a run on other draws, or one whose eval.json lacks per-episode draws, gets no row."""
    from leaper.stats import paired_comparison

    rng = np.random.default_rng(0)
    draws = [{"start": rng.random((4, 3)).tolist(), "physics": {"mass": rng.random(3).tolist()}} for _ in range(40)]
    other = [{**d, "physics": {"mass": [m + 0.1 for m in d["physics"]["mass"]]}} for d in draws]  # same starts, other physics
    outcomes = {"her": rng.random(40) < 0.2, "leaper": rng.random(40) < 0.8, "frontier": rng.random(40) < 0.5}

    def final_eval(successes, on):
        per = [{"episode": k, "success": bool(s), **d} for k, (s, d) in enumerate(zip(successes, on))]
        return json.dumps({**json.loads(eval_json("env3", "policy", float(np.mean(successes)), n=40)), "per_episode": per})

    runs = [("her", 0.0, "uniform", 0, draws), ("leaper", 0.5, "uniform", 0, draws), ("frontier", 0.5, "frontier", 0, other),
            ("leaper", 0.5, "uniform", 1, draws)]
    for name, alpha, mode, seed, on in runs:
        cfg = {"env": {"name": "env3"}, "reset": {"alpha": alpha, "plan": None, "plan_sampling": mode}, "seed": seed}
        make_run(tmp_path / f"{name}_{seed}", "train", cfg, {"metrics.csv": metrics_csv([0.0, 0.5]),
                                                            "eval.json": final_eval(outcomes[name], on)})
    cfg = {"env": {"name": "env3"}, "reset": {"alpha": 0.0, "plan": None, "plan_sampling": "uniform"}, "seed": 1}
    make_run(tmp_path / "her_1", "train", cfg, {"metrics.csv": metrics_csv([0.0]), "eval.json": eval_json("env3", "policy", 0.0)})
    text = compose_report([tmp_path]).markdown
    rows = [line for line in text.splitlines() if line.startswith("| env3 | 0 |") or line.startswith("| env3 | 1 |")]
    t = paired_comparison(outcomes["her"], outcomes["leaper"])
    assert t["only_a"] + t["only_b"] > 0
    assert rows == [f"| env3 | 0 | HER | QS LeaPER [reset.plan_sampling=uniform] | 40 | {outcomes['her'].sum()} / "
                    f"{outcomes['leaper'].sum()} | {t['both']} | {t['only_a']} / {t['only_b']} | {t['exact_mcnemar_p']:.2g} |"]


def test_methods_sharing_seeds_are_compared_seed_by_seed_and_a_run_that_never_got_there_counts_as_the_later(sweep):
    """Episodes to 80 %, paired by learner seed: a seed where only one run got there is that run's win (no number of
    episodes is invented for the other), both never is a tie, and the sign test and median ratio use only what was seen."""
    from scipy.stats import binomtest

    from leaper.stats import paired_seed_comparison

    inf = float("inf")
    t = paired_seed_comparison({0: 3000, 1: inf, 2: 4000, 3: inf, 7: 100}, {0: 1000, 1: 2000, 2: 4000, 3: inf, 5: 50})
    assert t == {"seeds": [0, 1, 2, 3], "a_first": 0, "b_first": 2, "ties": 2, "sign_test_p": binomtest(0, 2, 0.5).pvalue,
                 "median_ratio": 2.0}  # seeds 0 and 2: 3000 / 1000 and 4000 / 4000
    assert paired_seed_comparison({0: inf}, {0: inf})["sign_test_p"] == 1.0
    # In the report: HER (seed 0 at 400, seed 1 never) against QS LeaPER (200, 300); the weld run shares one seed only.
    text = compose_report([sweep]).markdown
    section = text.split("### Seed by seed: which method got to 80% first")[1].split("##")[0]
    assert [line for line in section.splitlines() if line.startswith("| env1")] == [
        "| env1 | HER | QS LeaPER | 0, 1 | 0 / 2 / 0 | 0.5 | 2.00 |"]
    # Runs whose configs name no seed (copies of the sweep's HER and QS LeaPER seed-0 runs) are not paired with each other.
    for run in ("0_alpha=0.0,seed=0", "2_alpha=0.5,seed=0"):
        copy = shutil.copytree(sweep / "sweep" / run, sweep / "sweep" / f"no_seed_{run}")
        cfg = yaml.safe_load((copy / ".hydra" / "config.yaml").read_text())
        del cfg["seed"]
        (copy / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
    assert "| env1 | HER | QS LeaPER | 0, 1 | 0 / 2 / 0 | 0.5 | 2.00 |" in compose_report([sweep]).markdown
    # A second HER run of seed 0 leaves no one HER value for seed 0: it is not paired, and one seed is no comparison.
    shutil.copytree(sweep / "sweep" / "0_alpha=0.0,seed=0", sweep / "sweep" / "again")
    assert "| env1 | HER | QS LeaPER |" not in compose_report([sweep]).markdown
