"""Checkpoint files: written atomically, read without executing pickled code.

A checkpoint is one `torch.save` file of plain containers, tensors and numbers (no TensorDict, no
numpy objects), so `torch.load(weights_only=True)` can read it: a file from elsewhere cannot run
code on load. It is written to a temporary file in the same folder and renamed into place, so a run
killed mid-write leaves the previous checkpoint intact. Format version and the learner's shape are
checked on load, and every problem is an `ArtifactError` with one line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDict

from leaper.errors import ArtifactError
from leaper.io import atomic_path

FORMAT = "leaper-ddpg-her/1"


def write_checkpoint(path: Path, state: dict[str, Any]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        torch.save({"format": FORMAT, **state}, tmp)
    return path


def read_checkpoint(path: Path) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise ArtifactError(f"no checkpoint at {path}")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated zip, wrong file type, or a pickle that needs code to load
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ArtifactError(f"corrupt or unreadable checkpoint {path}: {first[:200]}") from None
    if not isinstance(ckpt, dict) or ckpt.get("format") != FORMAT:
        got = ckpt.get("format") if isinstance(ckpt, dict) else type(ckpt).__name__
        raise ArtifactError(f"{path} is not a LeaPER training checkpoint (format {got!r}, expected {FORMAT!r})")
    return ckpt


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
