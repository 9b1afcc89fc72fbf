"""Input files of a command (plans, checkpoints), checked against the job's scene before any run folder.

An artifact carries its identity (env name and scene hash, `leaper.scene.scene_hash`), so a plan or
a checkpoint made for another scene, or another layout of the same scene, is refused in one line.
"""

from __future__ import annotations

from pathlib import Path

from leaper.envs.config import EnvConfig
from leaper.scene import Scene


def check_plan(path: str, env: EnvConfig) -> None:
    from leaper.planning.plan import Plan

    Plan.load(path).check_scene(Scene.from_config(env), path)


def check_checkpoint(path: str | None, env: EnvConfig) -> None:
    """A policy checkpoint (a run folder or a .pt file): readable, trained on this scene, with its observation."""
    if path is None:
        return
    from leaper.learning.checkpoint import check_observation, check_scene, read_checkpoint
    from leaper.learning.policy import checkpoint_file

    file = checkpoint_file(path)
    ckpt = read_checkpoint(file, mmap=True)
    check_scene(ckpt, Scene.from_config(env), Path(file))
    check_observation(ckpt, env.obs_velocities, Path(file))
