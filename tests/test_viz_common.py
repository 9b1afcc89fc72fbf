"""The shared Rerun/MCAP writers: what is written can be read back with the libraries' readers."""

import numpy as np
import rerun as rr

from leaper.viz.common import McapTrajectoryWriter, log_bodies, log_scene, open_recording, read_mcap


def test_rerun_recording_holds_scene_and_bodies(tmp_path, scene2):
    path = tmp_path / "x.rrd"
    rec = open_recording(path, "leaper_test", recording_id="run-1")
    log_scene(rec, scene2)
    for k in range(3):
        rec.set_time("step", sequence=k)
        log_bodies(rec, scene2, scene2.x_I + k * 0.01)
    rec.flush()
    del rec
    chunks = rr.chunk.RrdReader(str(path)).stream().to_chunks()
    entities = {c.entity_path for c in chunks}
    assert {"/world/table", "/world/walls", "/world/goal", "/world/bodies"} <= entities


def test_mcap_round_trip_and_atomic(tmp_path, scene1):
    path = tmp_path / "traj.mcap"
    states = np.stack([scene1.x_I + k * 0.001 for k in range(5)])
    with McapTrajectoryWriter(path) as w:
        w.add_trajectory("/plan", np.arange(5) * 0.1, states, extra={"step": np.arange(5)})
        assert not path.exists()  # only the temporary file exists until close
    msgs = read_mcap(path)["/plan"]
    assert len(msgs) == 5
    assert msgs[3]["bodies"]["target"]["y"] == states[3, 1, 1]
    assert msgs[4]["step"] == 4


def test_mcap_aborted_leaves_nothing(tmp_path, scene1):
    path = tmp_path / "traj.mcap"
    try:
        with McapTrajectoryWriter(path) as w:
            w.add_trajectory("/plan", [0.0], scene1.x_I[None])
            raise RuntimeError("boom")
    except RuntimeError:
        pass
    assert not path.exists() and not list(tmp_path.iterdir())
