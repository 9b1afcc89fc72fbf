"""Atomic artifact writing: a file is written beside its final name and renamed into place, so a
crash never leaves a half-written artifact that looks complete."""

from __future__ import annotations

import json
import os
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import numpy as np


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a hidden temporary path beside `path`; rename it onto `path` when the block succeeds.

    The temporary name keeps `path`'s suffix last, so writers that pick the format from it
    (matplotlib's savefig, numpy's savez) behave as with the final name. If the block fails, the
    temporary file is removed and `path` is left as it was.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomic(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def json_text(data: Any) -> str:
    """The JSON text every artefact of the project is written as (write_json_atomic), for printing it too."""
    return json.dumps(data, indent=2, default=json_default) + "\n"


def write_json_atomic(path: str | Path, data: Any) -> None:
    write_text_atomic(path, json_text(data))


def json_default(o: Any) -> Any:
    """numpy scalars and arrays, and paths, as plain JSON."""
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
