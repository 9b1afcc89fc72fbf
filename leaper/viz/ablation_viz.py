"""`ablation.rrd`: the CartPole study in Rerun.

Entities:
- `world/cartpole/...` (static): the optimal state distribution O and pi*'s nominal trajectory in
  the (x, theta) plane, with the supports of S and U drawn as boxes, so one can see which states
  each reset source offers.
- `metrics/ablation/<panel>/ratio_<r>/seed_<seed>/{kl,success_rate}`: every learning curve, on the
  `episodes` timeline (one series per setting and seed, named by its Lambda and ratio).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from leaper.ablation.mixtures import PANELS
from leaper.viz.common import closed, recording_file

try:
    import rerun as rr
except ImportError as exc:  # pragma: no cover - rerun-sdk is a core dependency
    raise ImportError("leaper.viz needs rerun-sdk: pip install 'rerun-sdk>=0.41'") from exc

COLOURS = {"optimal": (230, 120, 30), "nominal": (200, 30, 30), "start": (40, 160, 60), "uniform": (70, 100, 220)}


def _box(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    return closed(np.array([[low[0], low[1]], [high[0], low[1]], [high[0], high[1]], [low[0], high[1]]]))


def log_state_sources(
    rec: "rr.RecordingStream",
    optimal_states: np.ndarray,
    nominal: np.ndarray,
    start_low: np.ndarray,
    start_high: np.ndarray,
    bounds: np.ndarray,
    max_points: int = 20000,
) -> None:
    """O's states [k, 4] and pi*'s nominal trajectory [T+1, 4] as (x, theta) points; S and U as boxes."""
    pts = np.asarray(optimal_states)[:, [0, 2]]
    if len(pts) > max_points:
        pts = pts[np.linspace(0, len(pts) - 1, max_points).astype(int)]
    rec.log("world/cartpole/optimal", rr.Points2D(pts, colors=[COLOURS["optimal"]], radii=0.004), static=True)
    rec.log("world/cartpole/nominal", rr.LineStrips2D([nominal[:, [0, 2]]], colors=[COLOURS["nominal"]], radii=0.004), static=True)
    rec.log("world/cartpole/start_S", rr.LineStrips2D([_box(start_low[[0, 2]], start_high[[0, 2]])], colors=[COLOURS["start"]], radii=0.004), static=True)
    rec.log("world/cartpole/uniform_U", rr.LineStrips2D([_box(bounds[0, [0, 2]], bounds[1, [0, 2]])], colors=[COLOURS["uniform"]], radii=0.004), static=True)


def log_curves(rec: "rr.RecordingStream", rows: list[dict]) -> int:
    """Every (panel, ratio, seed) learning curve of ablation.csv rows; returns the number of series logged."""
    series: dict[tuple[str, float, int], list[dict]] = {}
    for r in rows:
        series.setdefault((r["panel"], float(r["ratio"]), int(r["seed"])), []).append(r)
    for (panel, ratio, seed), pts in sorted(series.items()):
        base = f"metrics/ablation/{panel}/ratio_{ratio:g}/seed_{seed}"
        name = f"{PANELS[panel].text} r={ratio:g} seed={seed}"
        for key in ("kl", "success_rate"):
            rec.log(f"{base}/{key}", rr.SeriesLines(names=[f"{name} {key}"]), static=True)
        for p in sorted(pts, key=lambda p: int(p["episodes"])):
            rec.set_time("episodes", sequence=int(p["episodes"]))
            rec.log(f"{base}/kl", rr.Scalars([float(p["kl"])]))
            rec.log(f"{base}/success_rate", rr.Scalars([float(p["success_rate"])]))
    return len(series)


def write_recording(path: Path, rows: list[dict], sources: dict | None, recording_id: str | None = None) -> Path:
    """Write `ablation.rrd` beside its final name and rename it into place (no half-written file that looks complete)."""
    path = Path(path)
    with recording_file(path, "leaper_ablate", recording_id=recording_id) as rec:
        if sources is not None:
            log_state_sources(rec, **sources)
        log_curves(rec, rows)
    return path
