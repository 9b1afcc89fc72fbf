"""Artifacts that know what they are, and bad inputs refused through the installed `leaper` command:
one line naming the problem and the fix, a non-zero exit, no run folder (exit codes: leaper/errors.py)."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pytest

from leaper.errors import ArtifactError
from leaper.learning.checkpoint import write_checkpoint
from leaper.planning.plan import Plan
from tests.test_user_scene import leaper, one_line_error


def still_plan(scene) -> Plan:
    """A two-state plan that holds still at x_I: enough to carry an identity."""
    return Plan(states=np.repeat(scene.x_I[None], 2, axis=0), controls=np.zeros((1, 3)), durations=[0.1],
                meta={"contact": "scripted"}).stamp(scene)


def test_plan_npz_carries_its_identity_without_plan_json(tmp_path, scene2):
    npz, js = still_plan(scene2).save(tmp_path)
    js.unlink()
    plan = Plan.load(npz)
    assert (plan.env, plan.scene_hash, plan.meta["contact"]) == ("env2", scene2.hash, "scripted")
    with np.load(npz, allow_pickle=False) as z:  # plain arrays: no pickle needed for the identity
        assert str(z["env"]) == "env2" and str(z["scene_hash"]) == scene2.hash


def test_plans_of_another_scene_or_layout_or_of_no_scene_are_refused(tmp_path, scene1, scene2):
    from tests.conftest import load_scene

    plan = still_plan(scene1)
    plan.check_scene(load_scene("env1", ["env.randomisation.enabled=false"]))  # physics settings: the same scene
    with pytest.raises(ArtifactError, match="made for env1, not env2"):
        plan.check_scene(scene2)
    with pytest.raises(ArtifactError, match="another layout of env1"):
        plan.check_scene(load_scene("env1", ["env.cubes.target=[0.5,0.22,0.0]"]))
    np.savez(tmp_path / "plan.npz", states=plan.states, controls=plan.controls, durations=plan.durations)  # an old, bare file
    with pytest.raises(ArtifactError, match="does not say which scene it is for"):
        Plan.load(tmp_path / "plan.npz").check_scene(scene1)


def test_truncated_and_foreign_plan_files_are_one_line(tmp_path, scene1):
    npz, _ = still_plan(scene1).save(tmp_path / "p")
    bad = tmp_path / "truncated.npz"
    bad.write_bytes(npz.read_bytes()[:300])
    text = tmp_path / "notes.npz"
    text.write_text("not a plan")
    for path in (bad, text):
        with pytest.raises(ArtifactError, match="corrupt plan file .*re-run `leaper plan`") as e:
            Plan.load(path)
        assert "\n" not in str(e.value)


@pytest.fixture()
def files(tmp_path, scene2):
    """An Env 2 plan without its plan.json, a truncated plan, an Env 2 checkpoint."""
    npz, js = still_plan(scene2).save(tmp_path / "env2plan")
    js.unlink()
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(npz.read_bytes()[:400])
    ckpt = write_checkpoint(tmp_path / "env2.pt", {"meta": {"env": "env2", "dims": [16, 2, 3], "config": {"env": asdict(scene2.config)}}})
    return {"plan2": npz, "truncated": truncated, "ckpt2": ckpt}


@pytest.mark.parametrize("args, expected", [
    (["train", "reset.plan={plan2}"], "the plan was made for env2, not env1; pass env=env2 or a plan of env1"),
    (["eval", "controller=open_loop", "plan={plan2}"], "the plan was made for env2, not env1"),
    (["train", "reset.plan={truncated}"], "corrupt plan file"),
    (["eval", "controller=ilqr", "plan={truncated}"], "corrupt plan file"),
    (["eval", "checkpoint={ckpt2}"], "was trained on env2, not env1; pass env=env2"),
    (["train", "train.resume_from={ckpt2}"], "was trained on env2, not env1"),
])
def test_bad_input_files_through_the_cli(tmp_path, files, args, expected):
    args = [a.format(**files) for a in args]
    line = one_line_error(leaper(args, tmp_path))
    assert expected in line and line.startswith(f"leaper {args[0]}: error: ")
    assert not (tmp_path / "outputs").exists()


def test_one_knob_decides_randomised_physics_in_eval():
    from leaper.compose import compose_typed
    from leaper.cli.eval import knob_notes
    from leaper.config import EvalCommand

    cfg = compose_typed("eval", EvalCommand, ["env.randomisation.enabled=false", "env.obs_noise.enabled=true"])
    assert (cfg.eval.randomise, cfg.eval.obs_noise) == (False, True) and knob_notes(cfg) == []
    cfg = compose_typed("eval", EvalCommand, [])
    assert (cfg.eval.randomise, cfg.eval.obs_noise) == (True, False)
    cfg = compose_typed("eval", EvalCommand, ["eval.randomise=false"])  # the eval key still works, and says so
    assert cfg.eval.randomise is False
    assert knob_notes(cfg) == ["eval.randomise=false overrides env.randomisation.enabled=true for this evaluation"]
