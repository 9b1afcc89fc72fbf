"""The policies shipped in policies/ load for their own scene and do what policies/README.md says they do."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from leaper.control.config import EvalConfig
from leaper.control.controllers import PolicyController
from leaper.envs.rearrangement import RearrangementEnv
from leaper.evaluation import evaluate
from tests.conftest import load_scene

POLICIES = Path(__file__).resolve().parents[1] / "policies"
RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
# (file, env, the eval.json of the training run's final evaluation: 100 episodes, eval seed 1000, randomised physics, from S,
#  at least how many of its episodes must end as recorded, and the bound on the median final-distance difference in m)
# Env 3's episodes are 150 steps against 50, so a rounding difference has three times as long to grow: its earlier
# (16-d) policy, trained on an AMD EPYC VM, re-run on an Intel Xeon VM ended 91 episodes as recorded with a median
# difference of 4.5 mm. The shipped (28-d) policy on the AMD EPYC VM: 100 and 0; with its actions 5 % too large 86 and
# 13.9 mm, 5 % too small 85 and 12.6 mm, so for it the 1 cm median bound is the one that fails a wrong policy.
SHIPPED = [("env1.pt", "env1", RESULTS / "env1_s0" / "leaper" / "eval.json", 90, 1e-4),
           ("env2.pt", "env2", RESULTS / "env2_alpha_c14d5bd" / "alpha0.2_s0" / "eval.json", 90, 1e-4),
           ("env3.pt", "env3", RESULTS / "env3_velocities_own_211c8f7" / "qs_s0" / "eval.json", 85, 1e-2)]


@pytest.mark.parametrize("name,env,recorded,agree,median_m", SHIPPED)
def test_a_shipped_policy_repeats_its_final_evaluation(name, env, recorded, agree, median_m):
    """Episode for episode, to floating-point differences between CPUs: on the CPU that trained a policy its evaluation
    repeats bit for bit, but on another (an AMD EPYC against an Intel Xeon VM) torch's and libm's kernels round
    differently and a few chaotic episodes end the other way (Env 2's policy on the Xeon: 97 of 100 as recorded, median
    final-distance difference 0.1 micrometre; Env 3's earlier policy: 91, 4.5 mm). So: most episodes end as recorded, and the median
    episode ends close to where it did (0.1 mm; 1 cm for Env 3's three-times-longer episodes). A broken policy,
    normaliser or scene agrees with neither (a policy that fails everything would still match Env 2's 11 recorded
    failures, far below 90; actions 5 % too large give Env 1 74 and 8 mm, Env 3 86 and 13.9 mm)."""
    path = POLICIES / name
    assert path.stat().st_size < 2_000_000  # a policy file, not a training checkpoint
    controller = PolicyController(path)
    assert controller.policy.meta["env"] == env
    scene = load_scene(env)
    assert controller.policy.meta["scene_hash"] == scene.hash  # the shipped scene file has not changed under it
    want = json.loads(recorded.read_text())
    # leaper eval's default batch size and seed, which the README's claim (it repeats the run's own evaluation) rests on
    run = RearrangementEnv(scene, num_envs=EvalConfig().num_envs, seed=want["seed"], randomise=True, threads=1)
    result = evaluate(run, controller, want["episodes"], want["seed"])
    got, recorded_episodes = result.to_json()["per_episode"], want["per_episode"]
    assert len(got) == len(recorded_episodes) == 100
    assert sum(g["success"] == r["success"] for g, r in zip(got, recorded_episodes)) >= agree
    assert np.median([abs(g["final_distance"] - r["final_distance"]) for g, r in zip(got, recorded_episodes)]) < median_m


def test_every_shipped_policy_is_tested_and_documented():
    files = sorted(p.name for p in POLICIES.glob("*.pt"))
    assert files == sorted(entry[0] for entry in SHIPPED)
    readme = (POLICIES / "README.md").read_text()
    assert all(f"policies/{name}" in readme for name in files)
