"""A user's own scene, one YAML file outside the package, through the installed `leaper` command:
`--config-dir DIR`, `--config-dir=DIR` and `hydra.searchpath=[file://DIR]` compose it exactly as
Hydra does; plan (weld), a tiny train and an eval run on it; a bad layout is refused before any
run folder exists."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.scene_files import write_scene

_BIN = Path(sys.executable).with_name("leaper")  # the console script of this environment's install
LEAPER = [str(_BIN)] if _BIN.is_file() else [sys.executable, "-m", "leaper.cli.main"]
TINY = ["train.episodes=4", "train.num_envs=2", "train.eval_every=2", "train.eval_episodes=2", "train.eval_num_envs=2",
        "train.final_eval_episodes=2", "train.checkpoint_every=2", "train.updates_per_cycle=2", "train.torch_threads=1",
        "train.record_rollouts=1", "agent.hidden=32", "agent.batch_size=16", "progress=false"]


def leaper(args, cwd, timeout=300):
    env = {**os.environ, "HYDRA_FULL_ERROR": "0", "OMP_NUM_THREADS": "1"}
    return subprocess.run(LEAPER + args, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


def one_line_error(r) -> str:
    assert r.returncode != 0
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    return lines[0]


def test_plan_train_and_eval_on_a_users_scene_file(tmp_path):
    from leaper.config import scene_config
    from leaper.learning.checkpoint import read_checkpoint
    from leaper.planning.plan import Plan
    from leaper.scene import Scene

    scenes = tmp_path / "my_scenes"
    scene = Scene.from_config(scene_config(write_scene(scenes)))
    work = tmp_path / "work"  # the user's working folder, away from the repository
    work.mkdir()

    r = leaper(["plan", "--config-dir", str(scenes), "env=corner", "planner.contact=weld", "progress=false",
                f"hydra.run.dir={work / 'plan'}", f"cache_dir={work / 'cache'}"], work)
    assert r.returncode == 0, r.stderr
    assert "solved corner (weld" in r.stdout
    plan = Plan.load(work / "plan" / "plan.npz")
    np.testing.assert_allclose(plan.states[0], scene.x_I)  # this file's x_I, not env1's
    assert scene.in_goal(plan.states[-1])
    assert plan.env == "corner" and plan.scene_hash == scene.hash

    r = leaper(["train", f"--config-dir={scenes}", "env=corner", f"reset.plan={work / 'plan' / 'plan.npz'}", *TINY,
                f"hydra.run.dir={work / 'train'}"], work)
    assert r.returncode == 0, r.stderr
    summary = json.loads((work / "train" / "eval.json").read_text())
    assert summary["env"] == "corner" and summary["train_episodes"] == 4
    meta = read_checkpoint(work / "train" / "checkpoints" / "final.pt")["meta"]
    assert meta["env"] == "corner" and meta["scene_hash"] == scene.hash and meta["horizon"] == 40

    r = leaper(["eval", f"hydra.searchpath=[file://{scenes}]", "env=corner", f"checkpoint={work / 'train'}",
                "eval.episodes=2", "eval.num_envs=2", "eval.record_episodes=1", "env.randomisation.enabled=false",
                f"hydra.run.dir={work / 'eval'}"], work)
    assert r.returncode == 0, r.stderr
    ev = json.loads((work / "eval" / "eval.json").read_text())
    assert ev["env"] == "corner" and ev["episodes"] == 2 and ev["settings"]["horizon"] == 40
    assert ev["settings"]["randomise"] is False and "nominal physics" in r.stdout  # env.randomisation.enabled decided it

    # the same checkpoint is refused for a shipped scene, in one line, before any run folder
    line = one_line_error(leaper(["eval", "env=env1", f"checkpoint={work / 'train'}", f"hydra.run.dir={work / 'no'}"], work))
    assert "was trained on corner, not env1" in line
    assert not (work / "no").exists()


@pytest.mark.parametrize("command, where, changes, expected", [
    ("plan", "--config-dir", {"cube2": "[0.95, 0.2, 0.0]"}, "cube2 at (0.950, 0.200) is off the table [0.0, 0.9] x [0.0, 0.7]"),
    ("train", "--config-dir=", {"cube2": "[0.33, 0.24, 0.0]"}, "x_I of scene corner is invalid: target overlaps cube2"),
    ("eval", "hydra.searchpath", {"goal": "[0.3, 0.8]"}, "env.goal.position=[0.3, 0.8] of scene corner is off the table"),
])
def test_a_bad_user_scene_is_refused_before_any_run_folder(tmp_path, command, where, changes, expected):
    scenes = tmp_path / "my_scenes"
    write_scene(scenes, **changes)
    search = {"--config-dir": ["--config-dir", str(scenes)], "--config-dir=": [f"--config-dir={scenes}"],
              "hydra.searchpath": [f"hydra.searchpath=[file://{scenes}]"]}[where]
    r = leaper([command, *search, "env=corner"], tmp_path)
    assert expected in one_line_error(r)
    assert not (tmp_path / "outputs").exists()


def test_an_unknown_user_scene_lists_what_the_search_path_holds(tmp_path):
    scenes = tmp_path / "my_scenes"
    write_scene(scenes)
    line = one_line_error(leaper(["plan", "--config-dir", str(scenes), "env=cornr"], tmp_path))
    assert "env=cornr: unknown option; available: " in line and "corner" in line and "env1" in line
    assert not (tmp_path / "outputs").exists()


def test_the_readmes_scene_example_is_the_scene_tested_end_to_end(tmp_path):
    """README.md's "Add your own scene" file composes to the scene the end-to-end test above plans, trains and
    evaluates (less its one physics thread), so the example a user copies is one that is known to work."""
    from leaper.config import scene_config

    readme = (Path(__file__).parents[1] / "README.md").read_text()
    block = readme.split("# myscenes/env/mine.yaml\n", 1)[1].split("```", 1)[0]
    mine = tmp_path / "readme" / "env" / "mine.yaml"
    mine.parent.mkdir(parents=True)
    mine.write_text(block)
    tested = scene_config(write_scene(tmp_path / "tested", name="mine"), ["env.physics.threads=1"])
    assert scene_config(mine, ["env.physics.threads=1"]) == tested
