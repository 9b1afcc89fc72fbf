"""Shared Rerun and MCAP output: recordings, the scene drawn top-down, trajectories for robotics tools.

Only `leaper.viz` imports rerun and mcap. Entity paths are namespaced: `world/...` (the scene),
`plan/...`, `metrics/train/...`, `metrics/eval/...`; timelines `step`, `episode`, `episodes`,
`env_steps`. Rerun's `Boxes2D` cannot rotate, so every footprint is a closed `LineStrips2D`.
"""

from __future__ import annotations

import json
import os
import uuid
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from leaper.io import atomic_path
from leaper.scene import BODIES, Scene

try:
    import rerun as rr
except ImportError as exc:  # pragma: no cover - rerun-sdk is a core dependency
    raise ImportError("leaper.viz needs rerun-sdk: pip install 'rerun-sdk>=0.41'") from exc

COLOURS = {
    "hand": (140, 140, 155),
    "target": (50, 190, 75),
    "cube2": (65, 100, 215),
    "cube3": (65, 100, 215),
    "wall": (25, 25, 25),
    "table": (200, 190, 170),
    "goal": (50, 200, 75),
}


def open_recording(path: str | Path, app_id: str, recording_id: str | None = None, serve: bool = False) -> "rr.RecordingStream":
    """A recording streamed to `path` (an .rrd file), and also served over gRPC when `serve`.

    One recording id per run: pass the run's id so that reopened (resumed) runs append to the
    same recording in the viewer.
    """
    rec = rr.RecordingStream(app_id, recording_id=recording_id or str(uuid.uuid4()))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if serve:
        server = rr.GrpcServerSink()
        rec.set_sinks(rr.FileSink(str(path)), server)
        print(f"rerun: live recording at {server.uri} (rerun --connect {server.uri})", flush=True)
    else:
        rec.save(str(path))
    return rec


@contextmanager
def recording_file(path: str | Path, app_id: str, recording_id: str | None = None) -> Iterator["rr.RecordingStream"]:
    """A recording written beside `path` and renamed onto it when the block completes, so a crash
    never leaves an .rrd that looks complete (plan.rrd, eval.rrd, ablation.rrd)."""
    with atomic_path(path) as tmp:
        rec = open_recording(tmp, app_id, recording_id=recording_id)
        try:
            yield rec
        finally:
            rec.flush()
            rec.disconnect()


def closed(poly: np.ndarray) -> np.ndarray:
    return np.vstack([poly, poly[:1]])


def log_scene(rec: "rr.RecordingStream", scene: Scene, entity: str = "world") -> None:
    """Table outline, walls and the goal disc, as static entities."""
    x0, x1, y0, y1 = scene.table
    table = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    rec.log(f"{entity}/table", rr.LineStrips2D([closed(table)], colors=[COLOURS["table"]], radii=0.002), static=True)
    walls = scene.wall_polygons()
    if walls:
        rec.log(f"{entity}/walls", rr.LineStrips2D([closed(w) for w in walls], colors=[COLOURS["wall"]], radii=0.004), static=True)
    r = scene.goal_radius
    rec.log(
        f"{entity}/goal",
        rr.Ellipses2D(centers=[scene.goal], half_sizes=[[r, r]], colors=[COLOURS["goal"]], line_radii=0.002),
        static=True,
    )


def body_strips(scene: Scene, state: np.ndarray) -> tuple[list[np.ndarray], list[tuple[int, int, int]]]:
    strips, colours = [], []
    for name, pieces in zip(BODIES, scene.footprints(np.asarray(state))):
        for p in pieces:
            strips.append(closed(p))
            colours.append(COLOURS[name])
    return strips, colours


def log_bodies(rec: "rr.RecordingStream", scene: Scene, state: np.ndarray, entity: str = "world/bodies") -> None:
    """The four bodies' footprints at one C-state, at the recording's current time."""
    strips, colours = body_strips(scene, state)
    rec.log(entity, rr.LineStrips2D(strips, colors=colours, radii=0.002))


class McapTrajectoryWriter:
    """Trajectories as JSON messages in an MCAP file (Foxglove and other robotics tools read it).

    One channel per topic; each message is one C-state: `{"t": s, "bodies": {name: {x, y, yaw}}, ...extra}`.
    The file is written beside its final name and renamed by `close()`, so a crash leaves no
    `.mcap` that looks complete.
    """

    SCHEMA = {
        "type": "object",
        "title": "leaper.SE2State",
        "properties": {
            "t": {"type": "number", "description": "seconds since the trajectory's start"},
            "bodies": {
                "type": "object",
                "description": "SE(2) pose (x, y in metres, yaw in radians, world frame) of each body",
                "additionalProperties": {
                    "type": "object",
                    "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "yaw": {"type": "number"}},
                },
            },
        },
    }

    def __init__(self, path: str | Path):
        from mcap.writer import Writer

        self.path = Path(path)
        self.tmp = self.path.with_name(f".{self.path.name}.tmp{os.getpid()}")
        self._file = open(self.tmp, "wb")
        self._writer = Writer(self._file)
        self._writer.start(profile="", library="leaper")
        self._schema = self._writer.register_schema(
            name="leaper.SE2State", encoding="jsonschema", data=json.dumps(self.SCHEMA).encode()
        )
        self._channels: dict[str, int] = {}
        self._seq = 0

    def add_trajectory(self, topic: str, times_s, states, extra: dict[str, Any] | None = None, start_ns: int = 0) -> None:
        """Append one trajectory: `states` [T, 4, 3] at `times_s` [T]; `extra` maps keys to per-step values."""
        if topic not in self._channels:
            self._channels[topic] = self._writer.register_channel(topic=topic, message_encoding="json", schema_id=self._schema)
        states = np.asarray(states, dtype=float)
        for k, (t, s) in enumerate(zip(np.asarray(times_s, dtype=float), states)):
            msg: dict[str, Any] = {
                "t": float(t),
                "bodies": {name: {"x": float(p[0]), "y": float(p[1]), "yaw": float(p[2])} for name, p in zip(BODIES, s)},
            }
            for key, values in (extra or {}).items():
                v = np.asarray(values)[k]
                msg[key] = v.tolist() if isinstance(v, np.ndarray) else (v.item() if isinstance(v, np.generic) else v)
            stamp = start_ns + int(round(t * 1e9))
            self._writer.add_message(self._channels[topic], log_time=stamp, publish_time=stamp, data=json.dumps(msg).encode(), sequence=self._seq)
            self._seq += 1

    def close(self) -> Path:
        self._writer.finish()
        self._file.close()
        os.replace(self.tmp, self.path)
        return self.path

    def abort(self) -> None:
        self._file.close()
        self.tmp.unlink(missing_ok=True)

    def __enter__(self) -> "McapTrajectoryWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


def read_mcap(path: str | Path) -> dict[str, list[dict]]:
    """All messages of an MCAP file written by `McapTrajectoryWriter`, decoded, per topic."""
    from mcap.reader import make_reader

    out: dict[str, list[dict]] = {}
    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages():
            out.setdefault(channel.topic, []).append(json.loads(message.data))
    return out
