"""The trained policy as a controller: observation + desired goal -> physical action, deterministic.

`load_policy(path)` accepts a run folder (it takes `checkpoints/final.pt`, else `checkpoints/last.pt`),
a checkpoint file or a policy file, and returns a `Policy` whose normalisers are inside, so evaluation and export
need nothing else. `write_policy_file` keeps only what that needs (actor, normalisers, meta with the
scene's identity; ~0.6 MB for 3 x 256 against a checkpoint's optimisers and replay buffer): the
`policy.pt` of a train run, small enough to ship in a repository. `export_onnx` writes the same function (normalisers, actor, action scaling) as
an ONNX graph for use outside Python training code; the graph's metadata records the scene it was
trained on (`env`, `scene_hash`), as the checkpoint's `meta` does.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch import nn

from leaper.errors import ArtifactError
from leaper.io import atomic_path
from leaper.learning.ddpg import GoalActor
from leaper.learning.normaliser import RunningNormaliser


class PolicyNet(nn.Module):
    """normalise(obs), normalise(goal) -> actor -> * action_high: one traceable module."""

    def __init__(self, actor: GoalActor, o_norm: RunningNormaliser, g_norm: RunningNormaliser, action_high):
        super().__init__()
        self.actor, self.o_norm, self.g_norm = actor, o_norm, g_norm
        self.register_buffer("action_high", torch.as_tensor(np.asarray(action_high, dtype=np.float32)))

    def forward(self, observation: torch.Tensor, desired_goal: torch.Tensor) -> torch.Tensor:
        return self.actor(self.o_norm(observation), self.g_norm(desired_goal)) * self.action_high


class Policy:
    """Deterministic goal-conditioned policy. `act(obs [B, obs_dim], goal [B, goal_dim]) -> [B, action_dim]`."""

    def __init__(self, net: PolicyNet, meta: dict | None = None):
        self.net = net.eval()
        self.meta = dict(meta or {})

    @property
    def obs_dim(self) -> int:
        return self.net.o_norm.mean.shape[0]

    @property
    def goal_dim(self) -> int:
        return self.net.g_norm.mean.shape[0]

    def act(self, observation: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        obs = torch.as_tensor(np.asarray(observation, dtype=np.float32)).reshape(-1, self.obs_dim)
        goal = torch.as_tensor(np.asarray(desired_goal, dtype=np.float32)).reshape(-1, self.goal_dim)
        with torch.inference_mode():
            return self.net(obs, goal).numpy()

    __call__ = act


def checkpoint_file(path: str | Path) -> Path:
    """The checkpoint a path names: a file, or a run folder's final (else last) checkpoint."""
    path = Path(path)
    if path.is_dir():
        for candidate in (path / "checkpoints" / "final.pt", path / "checkpoints" / "last.pt", path / "final.pt", path / "last.pt"):
            if candidate.is_file():
                return candidate
        raise ArtifactError(f"no checkpoint in {path}: expected checkpoints/final.pt or checkpoints/last.pt (a `leaper train` run folder)")
    if not path.is_file():
        raise ArtifactError(f"no checkpoint at {path}; give a `leaper train` run folder or a .pt checkpoint")
    return path


ACTOR_PREFIX = "actor_network_params.module."  # the actor's parameters inside the DDPG loss's state_dict


def write_policy_file(path: str | Path, meta: dict, agent_state: dict) -> Path:
    """policy.pt from a trainer's meta and `Agent.checkpoint_state()`; `leaper eval checkpoint=policy.pt` loads it."""
    import torch

    from leaper.learning.checkpoint import POLICY_FORMAT

    agent = {"loss": {k: v for k, v in agent_state["loss"].items() if k.startswith(ACTOR_PREFIX)},
             "o_norm": agent_state["o_norm"], "g_norm": agent_state["g_norm"]}
    path = Path(path)
    with atomic_path(path) as tmp:
        torch.save({"format": POLICY_FORMAT, "meta": meta, "agent": agent}, tmp)
    return path


def load_policy(path: str | Path) -> Policy:
    """The deterministic policy of a checkpoint (or of a run folder's final/last checkpoint)."""
    from leaper.learning.checkpoint import read_checkpoint

    ckpt = read_checkpoint(checkpoint_file(path))
    return policy_from_checkpoint(ckpt)


def policy_from_checkpoint(ckpt: dict) -> Policy:
    meta = ckpt["meta"]
    try:
        obs_dim, goal_dim, action_dim = meta["dims"]
        actor = GoalActor(obs_dim, goal_dim, action_dim, meta["hidden"], meta["layers"])
        o_norm, g_norm = RunningNormaliser(obs_dim), RunningNormaliser(goal_dim)
        actor_sd = {k[len(ACTOR_PREFIX):]: v for k, v in ckpt["agent"]["loss"].items() if k.startswith(ACTOR_PREFIX)}
        actor.load_state_dict(actor_sd)
        o_norm.load_state_dict(ckpt["agent"]["o_norm"])
        g_norm.load_state_dict(ckpt["agent"]["g_norm"])
    except (KeyError, RuntimeError, ValueError, TypeError) as exc:
        raise ArtifactError(f"checkpoint does not hold a policy of this version: {str(exc).splitlines()[0]}") from None
    o_norm.clip = g_norm.clip = float(meta["norm_clip"])
    return Policy(PolicyNet(actor, o_norm, g_norm, meta["action_high"]), meta)


def export_onnx(policy: Policy, path: str | Path) -> Path:
    """Write the policy (normalisers and action scaling included) as ONNX; inputs observation, desired_goal."""
    path = Path(path)
    obs = torch.zeros(1, policy.obs_dim)
    goal = torch.zeros(1, policy.goal_dim)
    with atomic_path(path) as tmp:
        torch.onnx.export(
            policy.net,
            (obs, goal),
            str(tmp),
            input_names=["observation", "desired_goal"],
            output_names=["action"],
            dynamic_axes={"observation": {0: "batch"}, "desired_goal": {0: "batch"}, "action": {0: "batch"}},
            dynamo=False,
        )
        _label_onnx(tmp, policy.meta)
    return path


def _label_onnx(path: Path, meta: dict) -> None:
    """Write env and scene_hash into the ONNX file's metadata_props (skipped without the onnx package)."""
    try:
        import onnx
    except ImportError:
        return
    from leaper.learning.checkpoint import checkpoint_identity

    env, digest = checkpoint_identity({"meta": meta})
    model = onnx.load(str(path))
    for key, value in (("leaper_format", "policy/1"), ("env", env), ("scene_hash", digest)):
        if value is not None:
            model.metadata_props.add(key=key, value=str(value))
    onnx.save(model, str(path))
