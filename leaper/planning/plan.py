"""The Plan artifact: the planner's trajectory xi_P of C-states and the controls between them.

`plan.npz` (the artifact contract of docs/commands/plan.md: other tools read these keys), loaded with `allow_pickle=False`:
- `states` float64 [T+1, 4, 3]: (x, y, yaw) of hand, target, cube 2, cube 3 (world frame, m / rad)
- `controls` float64 [T, 3]: the hand's SE(2) velocity (vx, vy, wz) applied from states[t]
- `durations` float64 [T]: seconds each control is held
- `env` (str) and `scene_hash` (str, `leaper.scene.scene_hash`) when known: the plan's identity, so
  a plan.npz copied without its plan.json is still refused for another scene
- `meta` (str): plan.json's content as JSON, so the sidecar is a convenience, not a requirement
`plan.json` holds the metadata (env, contact, seed, solved, planning_time_s, goal_distance_m,
target_path_m and hand_path_m, propagations, ...). Both are written to temporary files and renamed, npz last: a folder with a
`plan.npz` always has a complete plan.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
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

    def content_hash(self) -> str:
        """A digest of the arrays (states, controls, durations): one plan, however often it is saved or copied."""
        h = hashlib.sha256()
        for a in (self.states, self.controls, self.durations):
            h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
        return h.hexdigest()[:16]

    def path_length(self, body: int) -> float:
        """Metres body `body` (0 hand, 1 target, 2-3 cubes) travels along the plan's states: with the steps, how
        roundabout a plan is (Env 3's KPIECE1 plans: 1.79 m for seed 0's, 2.72 and 3.03 m for the detours of seeds 1 and 2)."""
        return float(np.linalg.norm(np.diff(self.states[:, body, :2], axis=0), axis=1).sum())

    @property
    def env(self) -> str | None:
        return self.meta.get("env")

    @property
    def scene_hash(self) -> str | None:
        return self.meta.get("scene_hash")

    def stamp(self, scene) -> "Plan":
        """Record which scene the plan is for (name and geometry hash); returns self."""
        self.meta.update(env=scene.name, scene_hash=scene.hash)
        return self

    def save(self, folder: Path) -> tuple[Path, Path]:
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        npz, js = folder / "plan.npz", folder / "plan.json"
        tmp_js = js.with_name(f".plan.json.tmp{os.getpid()}")
        tmp_js.write_text(json.dumps(self.meta, indent=2, default=float) + "\n")
        os.replace(tmp_js, js)
        tmp_npz = npz.with_name(f".plan.tmp{os.getpid()}.npz")
        # Strings are saved as numpy unicode arrays, which load with allow_pickle=False.
        identity = {k: np.str_(self.meta[k]) for k in ("env", "scene_hash") if self.meta.get(k) is not None}
        np.savez(tmp_npz, states=self.states, controls=self.controls, durations=self.durations,
                 meta=np.str_(json.dumps(self.meta, default=float)), **identity)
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
        fix = "re-run `leaper plan` (or give another plan.npz)"
        try:
            with np.load(path, allow_pickle=False) as z:
                if not isinstance(z, np.lib.npyio.NpzFile):
                    raise ValueError("not an .npz archive")
                missing = [k for k in ("states", "controls", "durations") if k not in z.files]
                if missing:
                    raise ArtifactError(f"{path} is not a plan: it lacks {', '.join(missing)}; {fix}")
                arrays = {k: z[k] for k in ("states", "controls", "durations")}
                stored = {k: str(z[k]) for k in ("meta", "env", "scene_hash") if k in z.files}
        except ArtifactError:
            raise
        except (KeyError, ValueError, OSError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile) as exc:
            reason = " ".join(str(exc).split()) or type(exc).__name__
            raise ArtifactError(f"corrupt plan file {path} ({reason[:120]}): truncated or not a plan.npz; {fix}") from None
        meta = _json(stored.pop("meta"), path) if "meta" in stored else {}
        meta.update(stored)  # the arrays' own identity wins over the embedded copy
        meta_path = path.with_suffix(".json")
        if meta_path.is_file():  # the sidecar: fuller metadata for plans written before the npz held it
            sidecar = _json(meta_path.read_text(), meta_path)
            meta = {**sidecar, **meta}
        return cls(**arrays, meta=meta)

    def check_env(self, env_name: str) -> None:
        if self.env is not None and self.env != env_name:
            raise ArtifactError(f"the plan was made for {self.env}, not {env_name}; pass env={self.env} or a plan of {env_name}")

    def check_scene(self, scene, path: str | Path | None = None) -> None:
        """Refuse a plan of another scene (name or geometry) in one line; an unlabelled plan too."""
        where = f"plan {path}" if path is not None else "the plan"
        if self.env is None:
            raise ArtifactError(f"{where} does not say which scene it is for (no env in plan.npz, no plan.json beside it); "
                                f"re-run `leaper plan env={scene.name}` to get a labelled plan")
        self.check_env(scene.name)
        if self.scene_hash is not None and self.scene_hash != scene.hash:
            raise ArtifactError(f"{where} was made for another layout of {scene.name} (scene hash {self.scene_hash}, this scene "
                                f"{scene.hash}): the scene file changed since; re-run `leaper plan` for it")

    def reset_state_ids(self, scene) -> list[int]:
        """Indices of the states that are valid MuJoCo reset states of `scene` (contact allowed, no deep
        overlap): the states LeaPER resets to in training and `eval.start=plan` starts from."""
        ids = [i for i, state in enumerate(self.states) if scene.state_problem(state) is None]
        if not ids:
            raise ArtifactError(f"none of the plan's {len(self.states)} states is a valid state of scene {scene.name}")
        return ids


def plan_for(scene, planner_cfg, seed: int, cache_dir, path: str | Path | None = None) -> Plan:
    """The plan a command runs on: the file at `path` (checked against `scene`), else the planner's
    plan for this scene, planner config and seed (from the content-hash cache, planned on a miss).

    `leaper train` (reset.plan=) and `leaper eval` (plan=) both resolve their plan here."""
    if path is not None:
        plan = Plan.load(path)
        plan.meta["path"] = str(path)  # the file it came from, not the path a copy's embedded meta recorded
        plan.check_scene(scene, path)
        return plan
    try:
        from leaper.planning.cache import get_plan
    except ImportError as exc:
        raise ArtifactError(f"no planner available to make a plan ({exc}): pass a plan.npz from `leaper plan`") from None
    plan = get_plan(scene, planner_cfg, seed, cache_dir)
    plan.check_scene(scene, plan.meta.get("path"))
    return plan


def _json(text: str, where: Path) -> dict[str, Any]:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ArtifactError(f"corrupt plan metadata in {where}: {exc}; re-run `leaper plan`") from None
    if not isinstance(data, dict):
        raise ArtifactError(f"corrupt plan metadata in {where}: expected a JSON object; re-run `leaper plan`")
    return data
