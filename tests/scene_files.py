"""A user's own scene file, written outside the package: a layout unlike env1-3 (a smaller table,
a short wall to the right of the path, the target pushed along the left side)."""

from __future__ import annotations

from pathlib import Path

CORNER = """\
# A user's scene: not one of the shipped ones, only a YAML file in the user's folder. It extends
# the base scene (the paper's hand, cubes, control and physics) and sets its own layout.
defaults:
  - base_scene
  - _self_
name: {name}
table: {{x_max: 0.9, y_max: 0.7}}
hand:
  start: {hand}
cubes:
  target: {target}
  others:
    - {cube2}
    - [0.75, 0.55, 0.3]
walls: [[0.6, 0.4, 0.2, 0.06, 0]]      # an int where a float goes, as users write YAML
goal: {{position: {goal}}}
horizon: 40
physics: {{threads: 1}}
"""

DEFAULTS = {"hand": "[0.3, 0.08, 0.0]", "target": "[0.3, 0.2, 0.0]", "cube2": "[0.7, 0.2, 0.0]", "goal": "[0.3, 0.52]"}


def write_scene(folder: Path, name: str = "corner", **changes: str) -> Path:
    """Write `folder/env/<name>.yaml` (the layout `--config-dir folder env=<name>` reads); returns the file."""
    path = Path(folder) / "env" / f"{name}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(CORNER.format(name=name, **{**DEFAULTS, **changes}))
    return path
