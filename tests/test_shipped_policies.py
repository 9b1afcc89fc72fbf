"""The policies shipped in policies/ load for their own scene and do what policies/README.md says they do."""

from __future__ import annotations

from pathlib import Path

import pytest

from leaper.control.config import EvalConfig
from leaper.control.controllers import PolicyController
from leaper.envs.rearrangement import RearrangementEnv
from leaper.evaluation import evaluate
from tests.conftest import load_scene

POLICIES = Path(__file__).resolve().parents[1] / "policies"
# (file, env, successes in the first 20 of its 100 final-evaluation episodes: eval seed 1000, randomised physics, from S)
SHIPPED = [("env1.pt", "env1", 18), ("env2.pt", "env2", 15)]


@pytest.mark.parametrize("name,env,successes", SHIPPED)
def test_a_shipped_policy_repeats_its_final_evaluation(name, env, successes):
    path = POLICIES / name
    assert path.stat().st_size < 2_000_000  # a policy file, not a training checkpoint
    controller = PolicyController(path)
    assert controller.policy.meta["env"] == env
    scene = load_scene(env)
    assert controller.policy.meta["scene_hash"] == scene.hash  # the shipped scene file has not changed under it
    # leaper eval's default batch size, which the README's claim (it repeats the run's own evaluation) rests on
    run = RearrangementEnv(scene, num_envs=EvalConfig().num_envs, seed=1000, randomise=True, threads=1)
    result = evaluate(run, controller, 20, 1000)
    assert result.successes == successes


def test_every_shipped_policy_is_tested_and_documented():
    files = sorted(p.name for p in POLICIES.glob("*.pt"))
    assert files == sorted(name for name, _, _ in SHIPPED)
    readme = (POLICIES / "README.md").read_text()
    assert all(f"policies/{name}" in readme for name in files)
