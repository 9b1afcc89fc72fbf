"""Checkpoint files: written atomically, read without executing pickled code.

A checkpoint is one `torch.save` file of plain containers, tensors and numbers (no TensorDict, no
numpy objects), so `torch.load(weights_only=True)` can read it: a file from elsewhere cannot run
code on load. It is written to a temporary file in the same folder and renamed into place, so a run
killed mid-write leaves the previous checkpoint intact. Format version and the learner's shape are
checked on load, and every problem is an `ArtifactError` with one line.

A checkpoint records its identity in `meta`: `env` (the scene's name) and `scene_hash` (its
geometry and task, `leaper.scene.scene_hash`), so `leaper eval` and `leaper train` can refuse a
checkpoint of another scene before they start (`check_scene`).
"""

from __future__ import annotations

import pickle
import re
from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDict

from leaper.errors import ArtifactError
from leaper.io import atomic_path

FORMAT = "leaper-ddpg-her/1"
POLICY_FORMAT = "leaper-policy/1"  # policy.pt: actor, normalisers and meta only (learning/policy.py)


def write_checkpoint(path: Path, state: dict[str, Any]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = state.get("meta")
    if isinstance(meta, dict) and "scene_hash" not in meta:
        env_cfg = (meta.get("config") or {}).get("env")
        if isinstance(env_cfg, dict) and "table" in env_cfg:  # a rearrangement scene (CartPole has no geometry hash)
            from leaper.scene import scene_hash

            state = {**state, "meta": {**meta, "scene_hash": scene_hash(env_cfg)}}
    with atomic_path(path) as tmp:
        torch.save({"format": FORMAT, **state}, tmp)
    return path


def read_checkpoint(path: Path, mmap: bool = False) -> dict[str, Any]:
    """The checkpoint's content; `mmap=True` maps tensors lazily (cheap when only `meta` is read)."""
    path = Path(path)
    if not path.is_file():
        raise ArtifactError(f"no checkpoint at {path}")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True, mmap=mmap)
    except pickle.UnpicklingError as exc:
        raise ArtifactError(_unsafe_message(path, exc)) from None
    except Exception as exc:  # truncated zip, wrong file type
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ArtifactError(f"corrupt or unreadable checkpoint {path}: {first[:200]}; give a checkpoint written by "
                            "`leaper train` (checkpoints/final.pt or last.pt)") from None
    if not isinstance(ckpt, dict) or ckpt.get("format") not in (FORMAT, POLICY_FORMAT):
        got = ckpt.get("format") if isinstance(ckpt, dict) else type(ckpt).__name__
        raise ArtifactError(f"{path} is not a LeaPER training checkpoint or policy file (format {got!r}, expected {FORMAT!r})")
    return ckpt


def _unsafe_message(path: Path, exc: Exception) -> str:
    """torch's refusal in one line, its warning kept whole: cut short, it read like advice to turn the check off."""
    text = " ".join(str(exc).split())
    detail = re.search(r"Trying to load (unsupported GLOBAL [^ ]+)|(Unsupported global: GLOBAL [^ ]+)", text)
    if not text.startswith("Weights only load failed") or detail is None:  # bytes that are no pickle at all
        reason = re.search(r"WeightsUnpickler error: (.*?) Check the documentation", text)
        return (f"corrupt or unreadable checkpoint {path}: not a torch checkpoint ({(reason.group(1) if reason else text)[:120]}); "
                "give a checkpoint written by `leaper train` (checkpoints/final.pt or last.pt)")
    what = next(g for g in detail.groups() if g)
    return (f"unsafe checkpoint {path}: it holds pickled Python objects ({what}), "
            "so torch.load(weights_only=True) refused it and LeaPER will not load it. torch says: re-running torch.load with "
            "weights_only=False will likely succeed, but it can result in arbitrary code execution; do it only if you got "
            "the file from a trusted source. A checkpoint from `leaper train` never needs that.")


def checkpoint_identity(ckpt: dict[str, Any]) -> tuple[str | None, str | None]:
    """(env, scene_hash) of a checkpoint; the hash is recomputed from the saved config for older files."""
    meta = ckpt.get("meta") or {}
    digest = meta.get("scene_hash")
    env_cfg = (meta.get("config") or {}).get("env")
    if digest is None and isinstance(env_cfg, dict) and "table" in env_cfg:
        from leaper.scene import scene_hash

        digest = scene_hash(env_cfg)
    return meta.get("env"), digest


def check_scene(ckpt: dict[str, Any], scene, path: Path) -> None:
    """Refuse, in one line, a checkpoint trained on another scene (name or geometry)."""
    env, digest = checkpoint_identity(ckpt)
    if env is None:
        raise ArtifactError(f"checkpoint {path} does not say which scene it was trained on; give a checkpoint of `leaper train`")
    if env != scene.name:
        raise ArtifactError(f"checkpoint {path} was trained on {env}, not {scene.name}; pass env={env} "
                            f"or a checkpoint trained on {scene.name}")
    if digest is not None and digest != scene.hash:
        raise ArtifactError(f"checkpoint {path} was trained on another layout of {env} (scene hash {digest}, this scene "
                            f"{scene.hash}): the scene file changed since; train on this scene or restore its file")


def check_observation(ckpt: dict[str, Any], obs_velocities: bool, path: Path) -> None:
    """Refuse, in one line, a policy trained with the other observation (`env.obs_velocities`: 28-d against 16-d);
    checkpoints from before the option have the paper's 16-d poses."""
    trained = bool((ckpt.get("meta") or {}).get("obs_velocities", False))
    if trained != bool(obs_velocities):
        raise ArtifactError(f"checkpoint {path} was trained with env.obs_velocities={str(trained).lower()} "
                            f"({28 if trained else 16}-d observations); pass env.obs_velocities={str(trained).lower()}")


def check_compatible(ckpt: dict, expected: dict[str, Any], path: Path) -> None:
    """Refuse a checkpoint whose env or network shape differs from the run that loads it."""
    meta = ckpt.get("meta", {})
    for key, want in expected.items():
        got = meta.get(key)
        if got != want:
            raise ArtifactError(f"checkpoint {path} does not match this run: {key} is {got!r} there, {want!r} here")


def buffer_state(buffer) -> dict[str, Any]:
    """The filled part of a replay buffer's storage as flat tensors, plus its write cursor."""
    n = len(buffer)
    data = {}
    if n:
        flat = buffer.storage[:n] if n < buffer.storage.max_size else buffer.storage[:]
        data = {k: v.clone() for k, v in flat.flatten_keys(".").items()}
    return {"len": n, "cursor": int(getattr(buffer._writer, "_cursor", n)), "data": data}


def load_buffer_state(buffer, state: dict[str, Any]) -> None:
    buffer.empty()
    n = int(state["len"])
    if n == 0:
        return
    td = TensorDict(state["data"], batch_size=[n]).unflatten_keys(".")
    buffer.extend(td)
    # A full buffer was extended in storage order; put the writer where it was.
    buffer._writer._cursor = int(state["cursor"])
