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
# (file, env, the eval.json of the training run's final evaluation: 100 episodes, eval seed 1000, randomised physics, from S)
SHIPPED = [("env1.pt", "env1", RESULTS / "env1_s0" / "leaper" / "eval.json"),
           ("env2.pt", "env2", RESULTS / "env2_alpha_c14d5bd" / "alpha0.2_s0" / "eval.json"),
           ("env3.pt", "env3", RESULTS / "env3_s0" / "leaper" / "eval.json")]


@pytest.mark.parametrize("name,env,recorded", SHIPPED)
def test_a_shipped_policy_repeats_its_final_evaluation(name, env, recorded):
    """Episode for episode, to floating-point differences between CPUs: on the CPU that trained a policy its evaluation
    repeats bit for bit, but on another (an AMD EPYC against an Intel Xeon VM) torch's and libm's kernels round
    differently and a few chaotic episodes end the other way (Env 1: 99 of 100 episodes end as recorded, success 0.90
    against 0.91; the earlier Env 2 policy 94). So: most episodes end as recorded, and the median episode ends
    within 0.1 mm of where it did (seen: under a micrometre). A broken policy, normaliser or scene agrees with neither (a policy
    that fails everything would still match Env 2's 11 recorded failures, far below 90)."""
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
    assert sum(g["success"] == r["success"] for g, r in zip(got, recorded_episodes)) >= 90
    assert np.median([abs(g["final_distance"] - r["final_distance"]) for g, r in zip(got, recorded_episodes)]) < 1e-4


def test_every_shipped_policy_is_tested_and_documented():
    files = sorted(p.name for p in POLICIES.glob("*.pt"))
    assert files == sorted(name for name, _, _ in SHIPPED)
    readme = (POLICIES / "README.md").read_text()
    assert all(f"policies/{name}" in readme for name in files)
