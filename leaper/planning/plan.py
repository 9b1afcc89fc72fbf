"""The Plan artifact: the planner's trajectory xi_P of C-states and the controls between them.

`plan.npz` (DESIGN.md contract), loaded with `allow_pickle=False`:
- `states` float64 [T+1, 4, 3]: (x, y, yaw) of hand, target, cube 2, cube 3 (world frame, m / rad)
- `controls` float64 [T, 3]: the hand's SE(2) velocity (vx, vy, wz) applied from states[t]
- `durations` float64 [T]: seconds each control is held
`plan.json` holds the metadata (env, contact, seed, solved, planning_time_s, goal_distance_m,
propagations, ...). Both are written to temporary files and renamed, npz last: a folder with a
`plan.npz` always has a complete plan.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from leaper.errors import ArtifactError


@dataclass
class Plan:
    states: np.ndarray  # [T+1, 4, 3]
    controls: np.ndarray  # [T, 3]
    durations: np.ndarray  # [T]
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        self.states = np.asarray(self.states, dtype=np.float64)
        self.controls = np.asarray(self.controls, dtype=np.float64).reshape(-1, 3)
        self.durations = np.asarray(self.durations, dtype=np.float64).reshape(-1)
        t = len(self.controls)
        if self.states.shape != (t + 1, 4, 3) or self.durations.shape != (t,):
            raise ArtifactError(
                f"inconsistent plan: states {self.states.shape}, controls {self.controls.shape}, durations {self.durations.shape}"
                " (expected [T+1, 4, 3], [T, 3], [T])"
            )

    def __len__(self) -> int:
        return len(self.controls)

    @property
    def env(self) -> str | None:
        return self.meta.get("env")

    def save(self, folder: Path) -> tuple[Path, Path]:
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        npz, js = folder / "plan.npz", folder / "plan.json"
        tmp_js = js.with_name(f".plan.json.tmp{os.getpid()}")
        tmp_js.write_text(json.dumps(self.meta, indent=2, default=float) + "\n")
        os.replace(tmp_js, js)
        tmp_npz = npz.with_name(f".plan.tmp{os.getpid()}.npz")
        np.savez(tmp_npz, states=self.states, controls=self.controls, durations=self.durations)
        os.replace(tmp_npz, npz)
        return npz, js

    @classmethod
    def load(cls, path: str | Path) -> "Plan":
        """Load `plan.npz` (or a folder holding it) and the `plan.json` beside it, if any."""
        path = Path(path)
        if path.is_dir():
            path = path / "plan.npz"
        if not path.is_file():
            raise ArtifactError(f"no plan at {path}; give the plan.npz written by `leaper plan`")
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in ("states", "controls", "durations")}
        except (KeyError, ValueError, OSError, EOFError) as exc:
            raise ArtifactError(f"corrupt plan file {path}: {exc}") from None
        meta_path = path.with_suffix(".json")
        meta = {}
        if meta_path.is_file():
            try:
                meta = json.loads(meta_path.read_text())
            except json.JSONDecodeError as exc:
                raise ArtifactError(f"corrupt plan metadata {meta_path}: {exc}") from None
        return cls(**arrays, meta=meta)

    def check_env(self, env_name: str) -> None:
        if self.env is not None and self.env != env_name:
            raise ArtifactError(f"the plan was made for {self.env}, not {env_name}; pass env={self.env} or a plan of {env_name}")

    def reset_state_ids(self, scene) -> list[int]:
        """Indices of the states that are valid MuJoCo reset states of `scene` (contact allowed, no deep
        overlap): the states LeaPER resets to in training and `eval.start=plan` starts from."""
        ids = [i for i, state in enumerate(self.states) if scene.state_problem(state) is None]
        if not ids:
            raise ArtifactError(f"none of the plan's {len(self.states)} states is a valid state of scene {scene.name}")
        return ids
