"""The study's Lambda mapping, job planning and summaries; `leaper ablate` end to end with a tiny budget."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from leaper.ablation.config import AblationConfig
from leaper.ablation.mixtures import PANELS, mixture_key
from leaper.ablation.study import plan_jobs, setting_rows, summarise
from leaper.errors import ConfigError

LEAPER = [sys.executable, "-m", "leaper.cli.main"]
# Seconds, not minutes: every panel at r = 0 and 1, one seed, a handful of episodes and updates.
TINY = ["ablate.ratios=[0,1]", "ablate.seeds=1", "ablate.episodes=4", "ablate.eval_every=2", "ablate.eval_episodes=20",
        "ablate.num_envs=2", "ablate.updates_per_cycle=2", "ablate.workers=1", "ablate.optimal.rollouts=40", "ablate.kl_reference=200",
        "agent.hidden=16", "agent.batch_size=32"]


def run(args, cwd, timeout=240):
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    return subprocess.run([*LEAPER, "ablate", *args], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


def test_lambda_maps_onto_reset_weights_as_the_paper_defines_it():
    # b: Lambda^{O=0}_{U,S}: no O; r is U's share.
    assert PANELS["b"].weights(0.25) == {"start": 0.75, "uniform": 0.25, "optimal": 0.0}
    # c: Lambda^{U=0}_{O,S}: no U; r is O's share.
    assert PANELS["c"].weights(1.0) == {"start": 0.0, "uniform": 0.0, "optimal": 1.0}
    # d: Lambda^{S=0.5}_{O,U}: S fixed at 0.5; r is O's share of the other half.
    assert PANELS["d"].weights(0.2) == pytest.approx({"start": 0.5, "uniform": 0.4, "optimal": 0.1})
    for panel in PANELS.values():
        for r in (0.0, 0.3, 1.0):
            assert sum(panel.weights(r).values()) == pytest.approx(1.0)
    assert PANELS["d"].text == "Lambda^{S=0.5}_{O,U}"


def test_identical_mixtures_train_once_per_seed_and_report_in_every_panel():
    cfg = AblationConfig(ratios=[0.0, 0.5, 1.0], seeds=2)
    jobs = plan_jobs(cfg, base_seed=10)
    # 9 settings; b0 = c0 (S alone), d0 = b0.5 (S+U halves), d1 = c0.5 (S+O halves): 6 distinct mixtures.
    assert len(jobs) == 6 * 2
    assert {j.seed for j in jobs} == {10, 11}
    shared = next(j for j in jobs if j.seed == 10 and mixture_key(j.weights) == (0.5, 0.5, 0.0))
    assert sorted(shared.settings) == [("b", 0.5), ("d", 0.0)]
    curve = [{"episodes": e, "env_steps": 60 * e, "updates": e, "kl": 1.0, "success_rate": 0.5, "wall_s": 0.1} for e in (0, 10)]
    rows = setting_rows(shared, curve)
    assert {(r["panel"], r["ratio"]) for r in rows} == {("b", 0.5), ("d", 0.0)} and len(rows) == 4
    # One setting only (a multirun job).
    assert len(plan_jobs(AblationConfig(panel="c", ratio=0.25, seeds=1), 3)) == 1


def test_summary_reports_final_values_and_episodes_to_threshold():
    rows = [{"panel": "b", "ratio": "0.5", "seed": s, "episodes": e, "kl": k, "success_rate": sr}
            for s, pts in ((0, [(0, 5.0, 0.0), (10, 2.0, 0.9)]), (1, [(0, 6.0, 0.0), (10, 4.0, 0.5)]))
            for e, k, sr in pts]
    (s,) = summarise(rows)
    assert s["final_kl"] == pytest.approx(3.0) and s["final_success_rate"] == pytest.approx(0.7)
    assert s["episodes_to_0.8"] == [10, None]


def test_config_validation_is_one_line():
    with pytest.raises(ConfigError, match="ablate.panel and ablate.ratio"):
        AblationConfig(panel="b").validate()
    with pytest.raises(ConfigError, match="ablate.panels"):
        AblationConfig(panels=["e"]).validate()
    with pytest.raises(ConfigError, match="ablate.ratios"):
        AblationConfig(ratios=[1.5]).validate()


def read_rows(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_tiny_ablate_writes_every_setting_figures_and_recording(tmp_path):
    out = tmp_path / "run"
    res = run([*TINY, f"hydra.run.dir={out}"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    rows = read_rows(out / "ablation.csv")
    settings = {(r["panel"], float(r["ratio"])) for r in rows}
    assert settings == {(p, r) for p in "bcd" for r in (0.0, 1.0)}
    for r in rows:  # evaluation points 0, 2, 4 of every setting; KL finite; weights as Lambda says
        w = PANELS[r["panel"]].weights(float(r["ratio"]))
        assert (float(r["w_start"]), float(r["w_uniform"]), float(r["w_optimal"])) == pytest.approx(tuple(w.values()))
        assert float(r["kl"]) == float(r["kl"]) and 0 <= float(r["success_rate"]) <= 1
    assert sorted({int(r["episodes"]) for r in rows}) == [0, 2, 4]
    # b r=0 and c r=0 are one training (S alone): identical curves.
    curve = lambda p: [(r["episodes"], r["kl"]) for r in rows if r["panel"] == p and float(r["ratio"]) == 0.0]  # noqa: E731
    assert curve("b") == curve("c")
    for panel in "bcd":
        for ext in ("png", "svg"):
            assert (out / f"ablation_{panel}.{ext}").stat().st_size > 1000
    assert (out / "ablation.rrd").stat().st_size > 0 and not (out / "ablation.partial.csv").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["optimal"]["success_rate"] == 1.0 and summary["jobs"] == 5
    assert json.loads((out / "run.json").read_text())["status"] == "completed"
    from rerun.chunk import RrdReader  # the recording holds the curves

    paths = {c.entity_path for c in RrdReader(str(out / "ablation.rrd")).stream().to_chunks()}
    assert "/metrics/ablation/d/ratio_1/seed_0/kl" in paths and "/world/cartpole/optimal" in paths


def test_multirun_one_setting_per_job_then_collect(tmp_path):
    sweep = tmp_path / "sweep"
    # Job folders by number: the default subdir names every override, too long a name for this many.
    res = run(["-m", *TINY, "ablate.panel=d", "ablate.ratio=0,1", f"hydra.sweep.dir={sweep}", "hydra.sweep.subdir=${hydra.job.num}"],
              cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    jobs = sorted(p.parent for p in sweep.rglob("ablation.csv"))
    assert len(jobs) == 2
    out = tmp_path / "collected"
    res = run([f"ablate.collect={sweep}", f"hydra.run.dir={out}"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    assert {(r["panel"], float(r["ratio"])) for r in read_rows(out / "ablation.csv")} == {("d", 0.0), ("d", 1.0)}
    assert (out / "ablation_d.png").exists() and (out / "ablation_d.svg").exists()


def test_env_kinds_are_refused_with_one_line_errors(tmp_path):
    for args, needle in ((["train", "env=cartpole"], "env=cartpole"), (["ablate", "env=env1"], "env=cartpole"),
                         (["ablate", "ablate.ratio=0.5"], "ablate.panel and ablate.ratio")):
        res = run_cmd(args, tmp_path)
        assert res.returncode != 0
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], res.stderr
    assert not (tmp_path / "outputs").exists()  # refused before any run folder exists


def run_cmd(args, cwd):
    return subprocess.run([*LEAPER, *args], cwd=cwd, capture_output=True, text=True, timeout=120)
