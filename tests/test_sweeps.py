"""Sweeps through Hydra launchers: a tiny 2 seeds x 2 alphas grid through joblib and
through submitit_local (the Slurm code path on one machine), then `leaper report` over the sweep;
a Ray launcher sweep against a local Ray instance that the test starts and stops."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

LEAPER = [sys.executable, "-m", "leaper.cli.main"]
TINY = ["train.episodes=4", "train.num_envs=2", "train.eval_every=2", "train.eval_episodes=2",
        "train.final_eval_episodes=2", "train.checkpoint_every=2", "agent.batch_size=32", "progress=false"]


def leaper(args, cwd, timeout=600):
    r = subprocess.run(LEAPER + args, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"leaper {' '.join(args)} failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r


@pytest.fixture(scope="module")
def weld_plan(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plan")
    leaper(["plan", "env=env1", "planner.contact=weld", "seed=0", "planner.time_limit=60", "progress=false",
            f"hydra.run.dir={folder}", f"cache_dir={folder / 'cache'}"], folder)
    return folder / "plan.npz"


def job_folders(sweep: Path) -> list[Path]:
    return sorted(p.parent.parent for p in sweep.rglob(".hydra/config.yaml"))


def check_sweep_then_report(root: Path, sweep: Path, expected_jobs: int) -> None:
    jobs = job_folders(sweep)
    assert len(jobs) == expected_jobs
    for job in jobs:  # every job completed in its own folder with its own artifacts
        assert json.loads((job / "run.json").read_text())["status"] == "completed", job
        assert (job / "metrics.csv").is_file() and (job / "eval.json").is_file()
    assert len({(j / "metrics.csv").resolve() for j in jobs}) == expected_jobs
    leaper(["report", str(sweep)], root)
    md = (sweep / "report" / "report.md").read_text()
    listing = md.split("## Runs")[1]
    for job in jobs:  # the report ran in `root`: it names runs relative to it
        assert f"`{job.resolve().relative_to(root.resolve())}`" in listing
    assert "| env1 | HER | 2 |" in md and "| env1 | Weld LeaPER | 2 |" in md
    assert (sweep / "report" / "learning_curves.png").is_file()


@pytest.mark.slow
@pytest.mark.parametrize("launcher", ["parallel", "local"])
def test_tiny_sweep_and_report(tmp_path, weld_plan, launcher):
    sweep = tmp_path / "sweep"
    leaper(["train", "-m", "seed=0,1", "reset.alpha=0,0.5", f"reset.plan={weld_plan}", *TINY,
            f"hydra/launcher={launcher}", f"hydra.sweep.dir={sweep}"], tmp_path)
    check_sweep_then_report(tmp_path, sweep, 4)


@pytest.mark.slow
def test_failed_job_does_not_lose_the_others(tmp_path, weld_plan):
    sweep = tmp_path / "sweep"
    # Bad input (a plan of another env, say) is refused before any job starts; what fails inside a job is
    # what only running it can tell: here the LeaPER job's planner finds no plan in 1 ms (an empty plan
    # cache), while the HER job needs no plan and must still finish.
    r = subprocess.run(LEAPER + ["train", "-m", "reset.alpha=0,0.5", "planner.time_limit=0.001", f"cache_dir={tmp_path / 'cache'}",
                                 *TINY, f"hydra.sweep.dir={sweep}"], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode != 0
    status = {j.name: json.loads((j / "run.json").read_text()) for j in job_folders(sweep)}
    ok = [s for name, s in status.items() if "reset.alpha=0," in name]
    bad = [s for name, s in status.items() if "reset.alpha=0.5," in name]
    assert ok[0]["status"] == "completed" and bad[0]["status"] == "failed"
    assert "no plan for env1" in bad[0]["error"]


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("ray", path=os.path.dirname(sys.executable)) is None, reason="ray not installed")
def test_ray_launcher_on_a_local_cluster(tmp_path, weld_plan):
    ray = os.path.join(os.path.dirname(sys.executable), "ray")
    port = "6391"
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    subprocess.run([ray, "start", "--head", f"--port={port}", "--num-cpus=2", "--include-dashboard=false",
                    "--disable-usage-stats"], check=True, capture_output=True, timeout=120, env=env)
    try:
        sweep = tmp_path / "sweep"
        leaper(["train", "-m", "seed=0,1", "reset.alpha=0,0.5", f"reset.plan={weld_plan}", *TINY,
                "hydra/launcher=ray_cluster", f"hydra.launcher.ray.init.address=127.0.0.1:{port}",
                "hydra.launcher.ray.remote.num_cpus=1", f"hydra.sweep.dir={sweep}"], tmp_path, timeout=900)
        check_sweep_then_report(tmp_path, sweep, 4)
    finally:
        subprocess.run([ray, "stop", "--force"], capture_output=True, timeout=120, env=env)


@pytest.mark.slow
def test_a_relaunched_job_continues_from_its_checkpoint(tmp_path, weld_plan):
    """What a requeued Slurm job does: the same job in the same folder resumes, no flag needed."""
    run = tmp_path / "run"
    common = ["reset.alpha=0.5", f"reset.plan={weld_plan}", *TINY, f"hydra.run.dir={run}"]
    leaper(["train", *common], tmp_path)
    first = (run / "metrics.csv").read_text().splitlines()
    r = leaper(["train", *common, "train.episodes=8"], tmp_path)
    assert "resuming" in r.stderr
    rows = (run / "metrics.csv").read_text().splitlines()
    assert rows[: len(first) - 1] == first[:-1] or rows[: len(first)] == first
    episodes = [int(float(line.split(",")[0])) for line in rows[1:]]
    assert episodes == sorted(set(episodes)) and episodes[-1] == 8  # no lost, no duplicated rows
