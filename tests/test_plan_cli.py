"""`leaper plan` end to end: the four artifacts, readable; a hopeless time limit fails cleanly."""

import json

import numpy as np
import rerun as rr

from leaper.planning import Plan, replay
from leaper.viz.common import read_mcap
from tests.conftest import load_scene
from tests.test_cli import run


def test_plan_writes_checked_plan_and_recordings(tmp_path):
    out = tmp_path / "run"
    r = run(["plan", "env=env2", "planner.contact=weld", f"hydra.run.dir={out}", f"cache_dir={tmp_path / 'cache'}"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "solved env2 (weld, rrt)" in r.stdout and "plan.npz" in r.stdout
    for name in ("plan.npz", "plan.json", "plan.rrd", "plan.mcap"):
        assert (out / name).is_file(), name
    meta = json.loads((out / "plan.json").read_text())
    assert meta["env"] == "env2" and meta["contact"] == "weld" and meta["seed"] == 0 and meta["solved"] is True
    assert meta["planning_time_s"] > 0 and meta["propagations"] > 0 and meta["algorithm"] == "rrt"
    plan = Plan.load(out / "plan.npz")
    scene = load_scene("env2")
    assert np.max(np.abs(replay(scene, plan) - plan.states)) <= 1e-3
    assert meta["goal_distance_m"] <= scene.goal_radius
    with np.load(out / "plan.npz", allow_pickle=False) as z:
        assert z["states"].dtype == np.float64 and z["states"].shape == (len(plan) + 1, 4, 3)
        assert str(z["env"]) == "env2" and str(z["scene_hash"]) == scene.hash  # its identity, without plan.json
    chunks = rr.chunk.RrdReader(str(out / "plan.rrd")).stream().to_chunks()
    entities = {c.entity_path for c in chunks}
    assert {"/plan/tree/target", "/plan/tree/hand", "/plan/path/target", "/world/bodies", "/world/walls"} <= entities
    msgs = read_mcap(out / "plan.mcap")["/plan"]
    assert len(msgs) == len(plan) + 1
    assert msgs[-1]["bodies"]["target"]["x"] == plan.states[-1, 1, 0]
    # the run also filled the plan cache that `leaper train` reads
    assert len(list((tmp_path / "cache").glob("*/plan.npz"))) == 1


def test_impossible_time_limit_exits_3_in_one_line_without_a_plan(tmp_path):
    out = tmp_path / "run"
    r = run(["plan", "env=env3", "planner.time_limit=0.05", f"hydra.run.dir={out}", f"cache_dir={tmp_path / 'cache'}"], tmp_path)
    assert r.returncode == 3
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    assert "no plan for env3" in lines[0] and "best goal distance" in lines[0]
    assert not (out / "plan.npz").exists() and not (out / "plan.rrd").exists()
    assert json.loads((out / "run.json").read_text())["status"] == "failed"
