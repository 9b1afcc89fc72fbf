"""The trained policy as a controller: load_policy from a checkpoint, and the ONNX export acts the same."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from leaper.errors import ArtifactError
from leaper.learning.policy import export_onnx, load_policy
from tests.test_learning import reach_trainer


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    torch.set_num_threads(1)
    trainer = reach_trainer(episodes=24, eval_every=24)
    trainer.train()
    folder = tmp_path_factory.mktemp("run")
    trainer.save(folder / "checkpoints" / "last.pt")
    return trainer, folder


def test_load_policy_reproduces_the_trainers_policy(trained):
    trainer, folder = trained
    obs = np.random.default_rng(0).uniform(-0.3, 0.3, size=(64, 2)).astype(np.float32)
    goal = np.tile(np.float32([0.3, 0.3]), (64, 1))
    for path in (folder, folder / "checkpoints" / "last.pt"):  # a run folder or the file
        policy = load_policy(path)
        assert np.array_equal(policy.act(obs, goal), trainer.policy().act(obs, goal))
    a = policy.act(obs, goal)
    assert a.shape == (64, 2) and a.dtype == np.float32 and np.all(np.abs(a) <= 1.0)
    # the normaliser is inside: the same inputs in a different batch give the same actions
    assert np.allclose(policy.act(obs[:3], goal[:3]), a[:3], atol=1e-6)


def test_onnx_export_gives_the_same_actions(trained, tmp_path):
    ort = pytest.importorskip("onnxruntime")
    _, folder = trained
    policy = load_policy(folder)
    path = export_onnx(policy, tmp_path / "policy.onnx")
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    obs = np.random.default_rng(1).uniform(-2, 2, size=(17, 2)).astype(np.float32)  # beyond the clip too
    goal = np.random.default_rng(2).uniform(-1, 1, size=(17, 2)).astype(np.float32)
    (onnx_action,) = session.run(["action"], {"observation": obs, "desired_goal": goal})
    np.testing.assert_allclose(onnx_action, policy.act(obs, goal), atol=1e-5)


def test_load_policy_errors_are_one_line(tmp_path):
    with pytest.raises(ArtifactError, match="no checkpoint in"):
        load_policy(tmp_path)
    (tmp_path / "x.pt").write_bytes(b"garbage")
    with pytest.raises(ArtifactError, match="corrupt or unreadable"):
        load_policy(tmp_path / "x.pt")


def test_wilson_interval():
    from leaper.stats import wilson_interval

    assert wilson_interval(0, 20) == (0.0, pytest.approx(0.1191, abs=1e-3))
    lo, hi = wilson_interval(100, 100)
    assert hi == 1.0 and lo == pytest.approx(0.9736, abs=1e-3)
    lo, hi = wilson_interval(50, 100)  # symmetric around 0.5, z = 1.645
    assert lo == pytest.approx(0.4189, abs=1e-3) and hi == pytest.approx(0.5811, abs=1e-3)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def test_a_policy_trained_with_velocities_is_evaluated_with_them(tmp_path):
    """env.obs_velocities end to end: the 28-d observation trains, its policy.pt says so, eval runs it with the flag
    and refuses it, in one line and before any run folder, without."""
    from tests.test_user_scene import TINY, leaper, one_line_error

    run = tmp_path / "train"
    r = leaper(["train", "reset=her", "env.obs_velocities=true", *TINY, f"hydra.run.dir={run}"], tmp_path)
    assert r.returncode == 0, r.stderr
    policy = load_policy(run / "policy.pt")
    assert policy.obs_dim == 28 and policy.meta["obs_velocities"] is True
    r = leaper(["eval", "controller=policy", f"checkpoint={run / 'policy.pt'}", "env.obs_velocities=true",
                "eval.episodes=2", "eval.num_envs=2", "progress=false", f"hydra.run.dir={tmp_path / 'eval'}"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "eval" / "eval.json").is_file()
    r = leaper(["eval", "controller=policy", f"checkpoint={run / 'policy.pt'}", "eval.episodes=2",
                f"hydra.run.dir={tmp_path / 'refused'}"], tmp_path)
    assert "trained with env.obs_velocities=true (28-d observations); pass env.obs_velocities=true" in one_line_error(r)
    assert not (tmp_path / "refused").exists()
