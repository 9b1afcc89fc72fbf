"""Several seeds in one process (leaper.learning.seeds): each seed trains as its own run would.

- The stacked update of K agents equals K separate fused updates on the same batches (parameters,
  Adam moments and step counts, loss outputs), from fresh optimisers and from ones with state.
- `GlobalRNG` gives each seed the global draws its own process would make.
- End to end through the installed CLI, for each train.seed_update: `leaper train seeds=[0,1]` writes
  one complete run folder per seed whose metrics and final evaluation match a separate
  `leaper train seed=1`; `leaper report` reads the seed folders as separate runs (the parent folder
  is not a run of its own); a resumed seeds run equals an uninterrupted one (metrics.csv, wall time aside).
"""

from __future__ import annotations

import copy
import csv
import json
import random

import numpy as np
import pytest
import torch

from leaper.errors import ConfigError
from leaper.learning.agent import Agent
from leaper.learning.config import AgentConfig
from leaper.learning.seeds import GlobalRNG, stacked_fused_update
from tests.test_fused_update import ACT, GOAL, OBS, T, random_episodes
from tests.test_user_scene import TINY, leaper, one_line_error

N = 3  # gradient steps per cycle


def seed_agents(k: int) -> list[Agent]:
    out = []
    for s in range(k):
        torch.manual_seed(s)
        a = Agent(AgentConfig(batch_size=16), OBS, GOAL, ACT, horizon=T)
        a.update_normalisers(random_episodes(20, seed=s))
        out.append(a)
    return out


def cycle_inputs(agents: list[Agent], cycle: int) -> list[tuple]:
    return [a.fused_inputs(random_episodes(N * 16 // T + 1, seed=100 * cycle + k)[: N * 16], N) for k, a in enumerate(agents)]


def params(a: Agent) -> list[torch.Tensor]:
    """Actor, critic, their targets, and the Adam state (step, moments) of each of their 16 tensors."""
    nets = [p.detach() for p in a.loss.parameters()]
    targets = [p for td in (a.loss.target_actor_network_params, a.loss.target_value_network_params) for p in td.values(True, True)]
    opt_state = [t for opt in (a.actor_opt, a.critic_opt) for s in opt.state.values() for t in s.values()]
    return nets + targets + opt_state


@pytest.mark.parametrize("cycles", [1, 3])
def test_stacked_update_equals_separate_updates(cycles):
    stacked, separate = seed_agents(3), seed_agents(3)
    for c in range(cycles):
        inputs = cycle_inputs(stacked, c)
        outs = stacked_fused_update([a.fused for a in stacked], inputs, N)
        ref = [a.fused(*x, N) for a, x in zip(separate, cycle_inputs(separate, c))]
        for a in stacked + separate:
            a.update_targets()
        for o, r in zip(outs, ref):
            for key in r:
                torch.testing.assert_close(o[key], r[key], rtol=1e-4, atol=1e-5)
    for a, b in zip(stacked, separate):
        pa, pb = params(a), params(b)
        assert len(pa) == len(pb) == 16 + 16 + 3 * 16
        for x, y in zip(pa, pb):
            torch.testing.assert_close(x, y, rtol=1e-4, atol=1e-5)
    # the seeds really are different learners
    assert not torch.allclose(params(stacked[0])[0], params(stacked[1])[0])


def test_stacked_update_refuses_seeds_at_different_steps():
    a, b = seed_agents(2)
    a.fused(*cycle_inputs([a], 0)[0], N)  # a has made N steps, b none
    with pytest.raises(ConfigError, match="different steps"):
        stacked_fused_update([a.fused, b.fused], cycle_inputs([a, b], 1), N)


def test_global_rng_keeps_each_seeds_draws():
    def draws():
        return torch.rand(3).tolist(), np.random.rand(2).tolist(), random.random()

    expected = []
    for s in (5, 6):
        torch.manual_seed(s)
        np.random.seed(s)
        random.seed(s)
        expected.append([draws(), draws()])
    rngs = []
    for s in (5, 6):
        torch.manual_seed(s)
        np.random.seed(s)
        random.seed(s)
        rngs.append(GlobalRNG())
    got = [[], []]
    for _ in range(2):  # interleaved: seed 5, seed 6, seed 5, seed 6
        for k, rng in enumerate(rngs):
            with rng.active():
                got[k].append(draws())
    assert got == expected


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_seeds_in_one_process_equal_separate_runs_and_resume(tmp_path):
    single = tmp_path / "single"
    r = leaper(["train", "reset=her", *TINY, "seed=1", f"hydra.run.dir={single}"], tmp_path)
    assert r.returncode == 0, r.stderr
    b = _rows(single / "metrics.csv")
    eb = json.loads((single / "eval.json").read_text())
    for update in ("stacked", "threads", "sequential"):
        both = tmp_path / update
        r = leaper(["train", "reset=her", *TINY, "seeds=[0,1]", f"train.seed_update={update}", f"hydra.run.dir={both}"], tmp_path)
        assert r.returncode == 0, r.stderr
        for s in (0, 1):
            run = both / f"seed_{s}"
            for name in ("metrics.csv", "eval.json", "policy.pt", "checkpoints/final.pt", "train.rrd", ".hydra/config.yaml"):
                assert (run / name).is_file(), name
            assert json.loads((run / "run.json").read_text())["status"] == "completed"
            assert json.loads((run / "eval.json").read_text())["train_seed"] == s
        a = _rows(both / "seed_1" / "metrics.csv")
        assert [r["episodes"] for r in a] == [r["episodes"] for r in b] == ["0", "2", "4"]
        for ra, rb in zip(a, b):
            for key in ("success_rate", "eval_goal_distance_m", "train_success_rate", "loss_value", "loss_actor", "q_mean"):
                assert float(ra[key]) == pytest.approx(float(rb[key]), rel=1e-3, abs=1e-5, nan_ok=True), (update, key)
        ea = json.loads((both / "seed_1" / "eval.json").read_text())
        assert ea["mean_final_distance"] == pytest.approx(eb["mean_final_distance"], rel=1e-3, abs=1e-5)
        assert ea["successes"] == eb["successes"]
        assert _rows(both / "seed_0" / "metrics.csv")[-1]["loss_value"] != a[-1]["loss_value"]  # two learners, not one copied

    # leaper report reads the seed folders as two HER runs of env1; the parent folder is not a run
    from leaper.analysis.runs import find_runs

    runs = find_runs([both])
    assert sorted(r.path.name for r in runs) == ["seed_0", "seed_1"] and all(r.ok for r in runs)
    assert runs[1].command_line.endswith("seed=1") and "seeds" not in runs[1].command_line

    # the whole run resumes from its folder: every seed continues from its own checkpoint, to exactly
    # what an uninterrupted run of the same seeds gives (each seed's generators come back with it)
    r = leaper(["train", "train.resume=true", f"hydra.run.dir={both}", "train.episodes=6"], tmp_path)
    assert r.returncode == 0, r.stderr
    whole = tmp_path / "whole"
    r = leaper(["train", "reset=her", *TINY, "train.episodes=6", "seeds=[0,1]", "train.seed_update=sequential",
                f"hydra.run.dir={whole}"], tmp_path)
    assert r.returncode == 0, r.stderr
    for s in (0, 1):
        resumed, uninterrupted = (_rows(d / f"seed_{s}" / "metrics.csv") for d in (both, whole))
        assert [row["episodes"] for row in resumed] == ["0", "2", "4", "6"]
        strip = lambda rows: [{k: v for k, v in row.items() if k != "wall_s"} for row in rows]  # noqa: E731
        assert strip(resumed) == strip(uninterrupted)
        assert json.loads((both / f"seed_{s}" / "eval.json").read_text())["train_episodes"] == 6
    (run,) = [r for r in find_runs([both]) if r.path.name == "seed_1"]
    assert run.command_line.endswith("seed=1; then leaper train train.resume=true train.episodes=6")


@pytest.mark.parametrize("args, message", [
    (["seed=[0,1]"], "several seeds in one process: seeds=[0,1,...]"),
    (["seeds=[0,0]"], "a seed appears twice"),
    (["seeds=[]"], "give the seeds to train"),
    (["seeds=[0,-1]"], "seeds=[0, -1]: seeds must be integers >= 0"),
    (["seeds=[0,1]", "train.resume_from=x.pt"], "resume the whole run with train.resume=true"),
    (["seeds=[0,1]", "agent.update=torchrl", "train.seed_update=stacked"], "train.seed_update=stacked needs agent.update=fused"),
])
def test_bad_seeds_are_refused_before_any_run_folder(tmp_path, args, message):
    run = tmp_path / "run"
    line = one_line_error(leaper(["train", "reset=her", *args, f"hydra.run.dir={run}"], tmp_path))
    assert message in line
    assert not run.exists()
