"""A user's own scene file, written outside the package: a layout unlike env1-3 (a smaller table,
a short wall to the right of the path, the target pushed along the left side)."""

from __future__ import annotations

from pathlib import Path

CORNER = """\
# A user's scene: not one of the shipped ones, only a YAML file in the user's folder.
name: {name}
table: {{x_min: 0.0, x_max: 0.9, y_min: 0.0, y_max: 0.7, friction: 0.5}}
hand:
  start: {hand}
  boxes:
    - [0.0, 0.0, 0.13, 0.03]
    - [-0.055, 0.0325, 0.02, 0.035]
    - [0.055, 0.0325, 0.02, 0.035]
  mass: 1.0
  friction: 0.5
cubes:
  size: 0.08
  mass: 0.3
  friction: 0.5
  target: {target}
  others:
    - {cube2}
    - [0.75, 0.55, 0.3]
walls: [[0.6, 0.4, 0.2, 0.06, 0.0]]
start_noise: {{position: 0.02, yaw: 0.2}}
goal: {{position: {goal}, radius: 0.05}}
horizon: 40
control_dt: 0.1
action_limits: [0.25, 0.25, 2.5]
physics: {{timestep: 0.002, kv: [200.0, 200.0, 2.0], force_factor: 6.0, hand_armature: 0.01, hand_height: 0.06, threads: 1}}
randomisation: {{enabled: true, mass_std: 2.0, friction_std: 2.0, min_fraction: 0.05}}
obs_noise: {{enabled: false, position: 0.01, yaw: 0.1}}
"""

DEFAULTS = {"hand": "[0.3, 0.08, 0.0]", "target": "[0.3, 0.2, 0.0]", "cube2": "[0.7, 0.2, 0.0]", "goal": "[0.3, 0.52]"}


def write_scene(folder: Path, name: str = "corner", **changes: str) -> Path:
    """Write `folder/env/<name>.yaml` (the layout `--config-dir folder env=<name>` reads); returns the file."""
    path = Path(folder) / "env" / f"{name}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(CORNER.format(name=name, **{**DEFAULTS, **changes}))
    return path
