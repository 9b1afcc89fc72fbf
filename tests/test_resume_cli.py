"""`leaper train train.resume=true hydra.run.dir=<run>`: the run's own saved config comes back, only
the overrides given at resume change it (and are printed), the original .hydra/config.yaml is kept."""

from __future__ import annotations

import csv
import json

from omegaconf import OmegaConf

from tests.test_user_scene import TINY, leaper, one_line_error


def episodes(run):
    with open(run / "metrics.csv") as f:
        return [int(r["episodes"]) for r in csv.DictReader(f)]


def test_resume_restores_the_saved_config_and_applies_only_new_overrides(tmp_path, capsys):
    from leaper.cli.common import typed_jobs
    from leaper.cli.resume import resume_argv
    from leaper.config import TrainCommand

    run = tmp_path / "run"
    r = leaper(["train", "reset=her", "agent.action_l2=0.5", *TINY, f"hydra.run.dir={run}"], tmp_path)
    assert r.returncode == 0, r.stderr
    original = (run / ".hydra" / "config.yaml").read_text()

    # No overrides: the run's own settings, not the package defaults (5000 episodes, action_l2 0.05)
    cfg = typed_jobs("train", TrainCommand, resume_argv(["train.resume=true", f"hydra.run.dir={run}"]))[0]
    assert (cfg.train.episodes, cfg.agent.action_l2, cfg.reset.alpha, cfg.train.resume) == (4, 0.5, 0.0, True)
    assert "no setting changed" in capsys.readouterr().err

    r = leaper(["train", "train.resume=true", f"hydra.run.dir={run}", "train.episodes=6"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "changed: train.episodes 4 -> 6" in r.stderr and "resumed from" in r.stderr
    assert episodes(run) == [0, 2, 4, 6]  # continued, not restarted
    summary = json.loads((run / "eval.json").read_text())
    assert summary["train_episodes"] == 6 and summary["alpha"] == 0.0
    assert (run / ".hydra" / "config.yaml").read_text() == original  # kept as it was
    resumed = OmegaConf.load(run / ".hydra" / "resume-1" / "config.yaml")
    assert resumed.train.episodes == 6 and resumed.agent.action_l2 == 0.5 and resumed.train.resume is True

    # a later resume starts from the latest resume's config (6 episodes), still without repeating anything
    cfg = typed_jobs("train", TrainCommand, resume_argv(["train.resume=true", f"hydra.run.dir={run}"]))[0]
    assert cfg.train.episodes == 6
    # a config group cannot change under a run
    line = one_line_error(leaper(["train", "train.resume=true", f"hydra.run.dir={run}", "env=env2"], tmp_path))
    assert "env=env2: a resumed run keeps its config groups" in line
    line = one_line_error(leaper(["train", "train.resume=true", f"hydra.run.dir={tmp_path / 'nothing'}"], tmp_path))
    assert "checkpoints/last.pt does not exist" in line


def test_a_run_saved_before_a_key_existed_resumes_with_it_at_its_default_or_overridden(tmp_path, capsys):
    """benchmarks/results/env1_s0/her ran before agent.n_step existed: its saved config lacks the key."""
    import shutil
    from pathlib import Path

    import pytest

    from leaper.cli.common import typed_jobs
    from leaper.cli.resume import resume_argv
    from leaper.config import TrainCommand
    from leaper.errors import ConfigError

    run = tmp_path / "old"
    shutil.copytree(Path(__file__).parents[1] / "benchmarks" / "results" / "env1_s0" / "her" / ".hydra", run / ".hydra")
    assert "n_step" not in (run / ".hydra" / "config.yaml").read_text()
    (run / "checkpoints").mkdir()
    (run / "checkpoints" / "last.pt").write_bytes(b"")  # only its presence is checked before composing
    cfg = typed_jobs("train", TrainCommand, resume_argv(["train.resume=true", f"hydra.run.dir={run}"]))[0]
    assert cfg.agent.n_step == 1 and cfg.reset.alpha == 0.0 and "no setting changed" in capsys.readouterr().err
    cfg = typed_jobs("train", TrainCommand, resume_argv(["train.resume=true", f"hydra.run.dir={run}", "agent.n_step=3"]))[0]
    assert cfg.agent.n_step == 3 and "changed: agent.n_step 1 -> 3" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="method=weld_leaper: a resumed run keeps its config groups"):
        resume_argv(["train.resume=true", f"hydra.run.dir={run}", "method=weld_leaper"])
