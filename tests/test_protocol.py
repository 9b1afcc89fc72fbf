"""The headline table's runs are the protocol: each is what its command composes at the shipped defaults today.

The README's headline (`leaper report ... --into README.md`) names its run folders. A run belongs there only if its
stored `.hydra/config.yaml` equals, key for key, what `leaper train` composes now from the choices that make one
protocol cell (env, method, seed, the plan it was given, thread counts); so a default changed after the runs (as
Env 3's learner was, on these very runs) either keeps them equal or fails here, and the table is rerun or moved.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import pytest
import yaml
from omegaconf import OmegaConf

from leaper.compose import compose_jobs
from leaper.config import flatten

ROOT = Path(__file__).resolve().parents[1]
# The choices that make a protocol cell, or that change only how fast a run goes; anything else is a setting of its own.
CELL = re.compile(r"^(env|seed|reset|method|planner\.contact|reset\.plan|train\.torch_threads|env\.physics\.threads|progress)=")
EPISODES = 5000  # the protocol's budget; train.episodes itself may differ in a run stopped early and resumed to it


def headline_runs() -> list[Path]:
    line = next(ln for ln in (ROOT / "README.md").read_text().splitlines() if ln.startswith("<!-- leaper report headline"))
    folders = re.findall(r"benchmarks/results/\S+", line.split(" --out ")[0])
    runs = sorted({p.parent.parent for f in folders for p in (ROOT / f).rglob("config.yaml") if p.parent.name == ".hydra"})
    assert runs, "the README's headline names no run folders"
    return runs


@pytest.mark.parametrize("run", headline_runs(), ids=lambda p: str(p.relative_to(ROOT / "benchmarks" / "results")))
def test_a_headline_run_is_at_the_shipped_defaults(run):
    overrides = yaml.safe_load((run / ".hydra" / "overrides.yaml").read_text())
    cell = [o for o in overrides if CELL.match(o)]
    stored = flatten(yaml.safe_load((run / ".hydra" / "config.yaml").read_text()))
    now = flatten(OmegaConf.to_container(compose_jobs("train", cell)[0], resolve=False))
    differ = {k: (v, now.get(k, "<no such key now>")) for k, v in stored.items()
              if not k.startswith("hydra") and k != "train.episodes" and v != now.get(k, "<no such key now>")}
    assert not differ, f"{run.name}: stored config differs from `leaper train {' '.join(cell)}` now: {differ}"
    rows = list(csv.DictReader((run / "metrics.csv").open()))
    assert int(rows[-1]["episodes"]) == EPISODES


def test_a_changed_default_is_caught(tmp_path):
    """The check above fails a run whose stored config has another value than the defaults compose (here Env 3's
    n_step as the paper's 1, as its runs before the learner defaults had)."""
    run = next(r for r in headline_runs() if "env3" in str(r))
    config = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
    config["agent"]["n_step"] = 1
    fake = tmp_path / run.name
    (fake / ".hydra").mkdir(parents=True)
    (fake / ".hydra" / "config.yaml").write_text(yaml.safe_dump(config))
    (fake / ".hydra" / "overrides.yaml").write_text((run / ".hydra" / "overrides.yaml").read_text())
    (fake / "metrics.csv").write_text((run / "metrics.csv").read_text())
    with pytest.raises(AssertionError, match="agent.n_step"):
        test_a_headline_run_is_at_the_shipped_defaults(fake)
