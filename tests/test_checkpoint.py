"""Checkpoints: a resumed run equals an uninterrupted one (in process, and across a SIGKILL through
the CLI), loading never runs pickled code, and a corrupt or mismatched checkpoint fails clearly."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from leaper.errors import ArtifactError
from leaper.learning.checkpoint import read_checkpoint, write_checkpoint
from tests.test_learning import reach_trainer


def params(trainer):
    return {k: v.clone() for k, v in trainer.agent.loss.state_dict().items()}


def test_resume_in_process_equals_uninterrupted(tmp_path):
    torch.set_num_threads(1)
    full = reach_trainer(seed=3, episodes=32, eval_every=8)
    full_history = full.train()

    first = reach_trainer(seed=3, episodes=32, eval_every=8)
    first.train(16)
    first.save(tmp_path / "last.pt")
    del first
    second = reach_trainer(seed=3, episodes=32, eval_every=8)
    second.load(tmp_path / "last.pt")
    history = second.train()

    strip = lambda rows: [{k: repr(v) for k, v in r.items() if k != "wall_s"} for r in rows]  # noqa: E731 (nan == nan)
    assert strip(history) == strip(full_history)
    assert second.counters["updates"] == full.counters["updates"] and len(second.buffer) == len(full.buffer)
    a, b = params(second), params(full)
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_checkpoint_is_loaded_weights_only(tmp_path):
    marker = tmp_path / "pwned"

    class Evil:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    path = tmp_path / "evil.pt"
    torch.save({"format": "leaper-ddpg-her/1", "x": Evil()}, path)
    with pytest.raises(ArtifactError, match="unsafe checkpoint") as e:
        read_checkpoint(path)
    assert not marker.exists()  # the pickled code never ran
    msg = str(e.value)
    assert "\n" not in msg and "GLOBAL posix.system" in msg
    # torch's advice is quoted whole, never cut before its warning (cut, it read like advice to disable the check)
    assert "weights_only=False will likely succeed, but it can result in arbitrary code execution; do it only if you got " \
           "the file from a trusted source" in msg

    # ... and so does `leaper eval` given that file, in one line, exit 2, without running it either
    r = subprocess.run([str(Path(sys.executable).with_name("leaper")), "eval", "controller=policy", f"checkpoint={path}",
                        f"hydra.run.dir={tmp_path / 'run'}"], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode == 2 and not marker.exists(), r.stderr
    line = r.stderr.strip()
    assert "\n" not in line and line.startswith("leaper eval: error: ") and "unsafe checkpoint" in line
    assert "do it only if you got the file from a trusted source" in line
    assert not (tmp_path / "run").exists()


def test_corrupt_and_mismatched_checkpoints_fail_with_one_line(tmp_path):
    trainer = reach_trainer(episodes=4)
    good = trainer.save(tmp_path / "last.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(good.read_bytes()[: 5000])
    with pytest.raises(ArtifactError, match="corrupt or unreadable") as e:
        trainer.load(bad)
    assert "\n" not in str(e.value)
    write_checkpoint(tmp_path / "other.pt", {"meta": {"dims": [16, 2, 3]}})
    with pytest.raises(ArtifactError, match="does not match this run: dims"):
        trainer.load(tmp_path / "other.pt")
    (tmp_path / "notes.pt").write_text("hello")
    with pytest.raises(ArtifactError):
        trainer.load(tmp_path / "notes.pt")


def test_a_checkpoint_records_and_checks_its_scene(tmp_path, scene1, scene2):
    from dataclasses import asdict

    from leaper.learning.checkpoint import check_scene, checkpoint_identity
    from tests.conftest import load_scene

    path = write_checkpoint(tmp_path / "env2.pt", {"meta": {"env": "env2", "config": {"env": asdict(scene2.config)}}})
    ckpt = read_checkpoint(path, mmap=True)
    assert ckpt["meta"]["scene_hash"] == scene2.hash  # written into the file, not only derivable
    assert checkpoint_identity({"meta": {"env": "env2", "config": {"env": asdict(scene2.config)}}}) == ("env2", scene2.hash)
    check_scene(ckpt, load_scene("env2", ["env.randomisation.enabled=false"]), path)  # other physics: the same scene
    with pytest.raises(ArtifactError, match="was trained on env2, not env1; pass env=env2"):
        check_scene(ckpt, scene1, path)
    with pytest.raises(ArtifactError, match="another layout of env2"):
        check_scene(ckpt, load_scene("env2", ["env.goal.position=[0.5,0.66]"]), path)


# --- the real thing: `leaper train`, SIGKILL, `train.resume=true` ------------------------------------

TINY = ["train.episodes=12", "train.eval_every=4", "train.eval_episodes=4", "train.eval_num_envs=4",
        "train.final_eval_episodes=4", "train.updates_per_cycle=4", "train.checkpoint_every=4", "train.torch_threads=1",
        "train.record_rollouts=1", "agent.hidden=32", "agent.batch_size=32", "progress=false"]


def leaper_train(run_dir: Path, plan: Path, *extra: str, wait=True):
    cmd = [sys.executable, "-m", "leaper.cli.main", "train", f"reset.plan={plan}", f"hydra.run.dir={run_dir}", *TINY, *extra]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if wait:
        out, err = proc.communicate(timeout=240)
        return proc.returncode, out, err
    return proc


def check_run_folder(run_dir: Path, out: str) -> None:
    """The artifacts of a finished `leaper train` (the run folder of docs/commands/train.md)."""
    import json

    from leaper.learning.policy import load_policy

    for name in ("metrics.csv", "train.rrd", "eval.json", "checkpoints/final.pt", "policy.pt", "policy.onnx", "plan.npz", "plan_states.csv"):
        assert str(run_dir / name) in out  # it prints where everything is
    ev = json.loads((run_dir / "eval.json").read_text())
    assert {"controller", "env", "episodes", "success_rate", "ci90_low", "ci90_high"} <= ev.keys()
    assert ev["controller"] == "policy" and ev["env"] == "env1" and ev["episodes"] == 4
    assert ev["ci90_low"] <= ev["success_rate"] <= ev["ci90_high"]
    r = rows(run_dir)
    assert [int(x["episodes"]) for x in r] == [0, 4, 8, 12]
    assert {"episodes", "env_steps", "updates", "success_rate"} <= r[0].keys()
    assert [int(x["updates"]) for x in r] == [0, 8, 16, 24] and int(r[-1]["env_steps"]) == 12 * 50
    assert json.loads((run_dir / "run.json").read_text())["status"] == "completed"
    policy = load_policy(run_dir)  # a run folder resolves to its final checkpoint
    assert policy.act(np.zeros((5, 16), np.float32), np.zeros((5, 2), np.float32)).shape == (5, 3)
    from rerun.chunk import RrdReader

    entities = {c.entity_path for c in RrdReader(str(run_dir / "train.rrd")).stream().to_chunks()}
    assert "/metrics/eval/success_rate" in entities and "/metrics/train/loss_value" in entities
    assert any(e.startswith("/rollouts/0/world/bodies") for e in entities)


def rows(run_dir: Path):
    with open(run_dir / "metrics.csv") as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory, scene1):
    from leaper.learning.scripted import scripted_push_plan

    folder = tmp_path_factory.mktemp("plan")
    npz, _ = scripted_push_plan(scene1).save(folder)
    return npz


@pytest.fixture(scope="module")
def full_dir(tmp_path_factory, plan_file):
    """An uninterrupted tiny run: what every interrupted and resumed run must reproduce."""
    run_dir = tmp_path_factory.mktemp("full") / "run"
    code, out, err = leaper_train(run_dir, plan_file)
    assert code == 0, err
    check_run_folder(run_dir, out)
    return run_dir


def signal_after_first_checkpoint(run_dir: Path, plan: Path, signum: int, *extra: str):
    proc = leaper_train(run_dir, plan, *extra, wait=False)
    last = run_dir / "checkpoints" / "last.pt"
    deadline = time.time() + 200
    while not last.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    proc.send_signal(signum)
    _, err = proc.communicate()
    assert not (run_dir / "eval.json").exists(), "the run finished before the signal came"
    return proc.returncode, err


def test_sigkilled_run_resumes_to_the_uninterrupted_result(tmp_path, plan_file, full_dir):
    killed_dir = tmp_path / "killed"
    signal_after_first_checkpoint(killed_dir, plan_file, signal.SIGKILL)

    code, out, err = leaper_train(killed_dir, plan_file, "train.resume=true")
    assert code == 0, err
    assert "resumed from" in err
    assert rows(killed_dir) == rows(full_dir)  # no lost, no duplicated rows, same values
    a = read_checkpoint(killed_dir / "checkpoints" / "final.pt")
    b = read_checkpoint(full_dir / "checkpoints" / "final.pt")
    assert all(torch.equal(a["agent"]["loss"][k], b["agent"]["loss"][k]) for k in b["agent"]["loss"])
    assert a["counters"]["episodes"] == b["counters"]["episodes"] == 12


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_and_sigterm_save_mark_interrupted_and_resume_to_the_uninterrupted_result(tmp_path, plan_file, full_dir, signum):
    import json

    run_dir = tmp_path / "stopped"
    code, err = signal_after_first_checkpoint(run_dir, plan_file, signum)
    assert code == 128 + signum, err
    name = signal.Signals(signum).name
    assert f"interrupted ({name}) at" in err and "train.resume=true" in err and "Traceback" not in err
    assert json.loads((run_dir / "run.json").read_text())["status"] == "interrupted"
    saved = read_checkpoint(run_dir / "checkpoints" / "last.pt")["counters"]["episodes"]
    assert [int(r["episodes"]) for r in rows(run_dir)][-1] <= saved < 12  # the rows so far, none beyond the checkpoint
    code, out, err = leaper_train(run_dir, plan_file, "train.resume=true")
    assert code == 0, err
    assert rows(run_dir) == rows(full_dir)


def tiny_command(run_dir: Path, plan: Path, *extra: str):
    from leaper.compose import compose_typed
    from leaper.config import TrainCommand

    return compose_typed("train", TrainCommand, [f"reset.plan={plan}", *TINY, *extra])


def test_resume_without_a_checkpoint_and_corrupt_checkpoint_fail_cleanly(tmp_path, plan_file):
    from leaper.cli.train_job import train

    with pytest.raises(ArtifactError, match="train.resume=true but") as e:
        train(tiny_command(tmp_path, plan_file, "train.resume=true"), tmp_path)
    assert "\n" not in str(e.value)
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(ArtifactError, match="corrupt or unreadable checkpoint") as e:
        train(tiny_command(tmp_path, plan_file, f"train.resume_from={bad}"), tmp_path)
    assert "\n" not in str(e.value)
    assert not (tmp_path / "metrics.csv").exists() and not (tmp_path / "eval.json").exists()


def test_a_train_run_is_evaluated_from_the_plan_states_it_reset_to(tmp_path, full_dir):
    """`leaper eval eval.start=plan checkpoint=<train run>` takes the run's own plan.npz."""
    import json

    from leaper.planning.plan import Plan

    run = tmp_path / "eval"
    cmd = [sys.executable, "-m", "leaper.cli.main", "eval", "controller=policy", f"checkpoint={full_dir}", "eval.start=plan",
           "eval.episodes=4", "eval.num_envs=4", "eval.record_episodes=1", f"hydra.run.dir={run}"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    assert p.returncode == 0, p.stderr
    assert "from 4 of the plan's" in p.stdout
    ev = json.loads((run / "eval.json").read_text())
    plan = Plan.load(full_dir / "plan.npz")
    assert ev["settings"]["start"] == "plan" and ev["settings"]["plan"]["path"] == str(full_dir / "plan.npz")
    assert [row["start_index"] for row in ev["by_start_index"]] == [0, 1, 2, 3]
    for e in ev["per_episode"]:  # every episode started in the plan state it names
        np.testing.assert_allclose(e["start"], plan.states[e["start_index"]], atol=1e-9)


def test_a_frontier_curriculum_run_resumes_to_the_uninterrupted_result(tmp_path, plan_file):
    """The curriculum's per-state estimates decide later draws: they must survive a SIGKILL and resume."""
    frontier = ("reset.plan_sampling=frontier", "reset.alpha=1.0")
    full = tmp_path / "full"
    code, out, err = leaper_train(full, plan_file, *frontier)
    assert code == 0, err
    killed = tmp_path / "killed"
    signal_after_first_checkpoint(killed, plan_file, signal.SIGKILL, *frontier)
    code, out, err = leaper_train(killed, plan_file, *frontier, "train.resume=true")
    assert code == 0, err
    assert rows(killed) == rows(full)
    assert (killed / "plan_states.csv").read_text() == (full / "plan_states.csv").read_text()
    states = read_checkpoint(full / "checkpoints" / "final.pt")["plan_states"]
    assert sum(states["started"]) == 12  # alpha 1: every training episode started from the plan
    last = rows(full)[-1]  # metrics.csv's plan-state counts agree with plan_states.csv's estimates
    with open(full / "plan_states.csv") as f:
        estimates = [float(r["success_estimate"]) for r in csv.DictReader(f) if r["episodes"] == last["episodes"]]
    assert int(last["plan_states"]) == len(estimates) and int(last["plan_learned"]) == sum(e >= 0.5 for e in estimates)


def test_the_policy_file_evaluates_like_its_checkpoint_and_is_not_a_training_checkpoint(tmp_path, plan_file, full_dir):
    """policy.pt: what eval needs and nothing else (the file a repository can ship)."""
    import json

    from leaper.learning.policy import load_policy
    from leaper.cli.train_job import train

    small, full = full_dir / "policy.pt", full_dir / "checkpoints" / "final.pt"
    assert small.stat().st_size < full.stat().st_size / 5
    obs, goal = np.random.default_rng(0).normal(size=(7, 16)).astype(np.float32), np.full((7, 2), 0.5, np.float32)
    np.testing.assert_array_equal(load_policy(small).act(obs, goal), load_policy(full_dir).act(obs, goal))
    assert load_policy(small).meta["scene_hash"] == read_checkpoint(full)["meta"]["scene_hash"]
    run = tmp_path / "eval"
    cmd = [sys.executable, "-m", "leaper.cli.main", "eval", "controller=policy", f"checkpoint={small}", "eval.episodes=4",
           "eval.num_envs=4", "eval.record_episodes=0", f"hydra.run.dir={run}"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    assert p.returncode == 0, p.stderr
    # one evaluator: the train run's final evaluation is leaper eval's, episode for episode
    ours, theirs = json.loads((run / "eval.json").read_text()), json.loads((full_dir / "eval.json").read_text())
    assert ours["episodes"] == theirs["episodes"] == 4 and ours["seed"] == theirs["seed"] == 1000
    assert [e["final_distance"] for e in ours["per_episode"]] == [e["final_distance"] for e in theirs["per_episode"]]
    assert set(ours) - {"by_start_index"} <= set(theirs) and theirs["train_episodes"] == 12
    with pytest.raises(ArtifactError, match="is a policy file") as e:
        train(tiny_command(tmp_path, plan_file, f"train.resume_from={small}"), tmp_path / "resumed")
    assert "\n" not in str(e.value)
