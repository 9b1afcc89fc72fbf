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
# difference of 4.5 mm. The shipped (28-d) policy is more sensitive still: on the AMD EPYC VM that trained it, it
# repeats 100 of 100 exactly, but with its actions scaled by 1 +- 1e-6 (a rounding-sized change, as another CPU makes)
# it ends 87 / 91 episodes as recorded, 10.6 / 10.4 mm apart on the median; by 1.05 86 and 13.9 mm; by 0.5 46 and
# 7.6 cm; by 0 (a dead policy) 17 and 40.8 cm. So across CPUs its test can tell a broken policy, normaliser or scene
# (bounds 75 episodes and 3 cm) but not a 5 % action error: test_a_shipped_policy_takes_its_recorded_actions does.
SHIPPED = [("env1.pt", "env1", RESULTS / "env1_s0" / "leaper" / "eval.json", 90, 1e-4),
           ("env2.pt", "env2", RESULTS / "env2_alpha_c14d5bd" / "alpha0.2_s0" / "eval.json", 90, 1e-4),
           ("env3.pt", "env3", RESULTS / "env3_velocities_own_211c8f7" / "qs_s0" / "eval.json", 75, 3e-2)]


@pytest.mark.parametrize("name,env,recorded,agree,median_m", SHIPPED)
def test_a_shipped_policy_repeats_its_final_evaluation(name, env, recorded, agree, median_m):
    """Episode for episode, to floating-point differences between CPUs: on the CPU that trained a policy its evaluation
    repeats bit for bit, but on another (an AMD EPYC against an Intel Xeon VM) torch's and libm's kernels round
    differently and a few chaotic episodes end the other way (Env 2's policy on the Xeon: 97 of 100 as recorded, median
    final-distance difference 0.1 micrometre; Env 3's earlier policy: 91, 4.5 mm). So: most episodes end as recorded, and the median
    episode ends close to where it did (0.1 mm; 3 cm for Env 3's three-times-longer, chaotic episodes). A broken policy,
    normaliser or scene agrees with neither (a policy that fails everything would still match Env 2's 11 recorded
    failures, far below 90; actions 5 % too large give Env 1 74 and 8 mm; Env 3's dead policy 17 and 40.8 cm)."""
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


ACTIONS = Path(__file__).resolve().parent / "data" / "shipped_policy_actions.npz"


class _Recording:
    """A controller that passes through to another and keeps the observations it is given at `steps`."""

    def __init__(self, controller, steps=(0, 10, 20, 30)):
        self.controller, self.steps, self.obs, self.goals = controller, steps, [], []
        self.name = controller.name

    def reset(self, *args, **kwargs):
        self.controller.reset(*args, **kwargs)

    def act(self, obs, t):
        if t in self.steps:
            self.obs.append(np.array(obs["observation"])), self.goals.append(np.array(obs["desired_goal"]))
        return self.controller.act(obs, t)


def record_actions(path: Path = ACTIONS) -> None:
    """Write the fixture below: per shipped policy, 80 observations its own evaluation meets (`evaluate`'s first 20
    episodes at eval seed 1000, steps 0, 10, 20 and 30) with the actions it takes there. Rerun
    (`python -m tests.test_shipped_policies`) when a policy file is replaced."""
    data = {}
    for name, env, recorded, _, _ in SHIPPED:
        seed = json.loads(recorded.read_text())["seed"]
        recording = _Recording(PolicyController(POLICIES / name))
        evaluate(RearrangementEnv(load_scene(env), num_envs=20, seed=seed, randomise=True, threads=1), recording, 20, seed)
        obs, goals = np.concatenate(recording.obs), np.concatenate(recording.goals)
        stem = name.removesuffix(".pt")
        data |= {f"{stem}_obs": obs, f"{stem}_goal": goals, f"{stem}_action": recording.controller.policy.act(obs, goals)}
    np.savez_compressed(path, **data)


@pytest.mark.parametrize("name", [entry[0] for entry in SHIPPED])
def test_a_shipped_policy_takes_its_recorded_actions(name):
    """Across CPUs a chaotic episode cannot repeat (Env 3's policy scaled by 1 + 1e-6 ends 9-13 episodes the other way),
    but one step can: the policy's actions on observations its evaluation met, recorded with it, agree to float32
    rounding on any CPU, while a 5 % action error, a wrong normaliser or another policy is off by far more."""
    stem = name.removesuffix(".pt")
    fixture = np.load(ACTIONS)
    policy = PolicyController(POLICIES / name).policy
    got = policy.act(fixture[f"{stem}_obs"], fixture[f"{stem}_goal"])
    want = fixture[f"{stem}_action"]
    assert len(want) == 80 and np.abs(want).max() > 0.05  # the fixture holds real, moving actions
    np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-5)
    assert not np.allclose(1.05 * got, want, rtol=1e-4, atol=1e-5)  # what a 5 % error would look like here


def test_every_shipped_policy_is_tested_and_documented():
    files = sorted(p.name for p in POLICIES.glob("*.pt"))
    assert files == sorted(entry[0] for entry in SHIPPED)
    readme = (POLICIES / "README.md").read_text()
    assert all(f"policies/{name}" in readme for name in files)


if __name__ == "__main__":
    record_actions()
