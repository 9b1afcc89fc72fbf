"""Finding runs by what they saved, not by folder names.

A run folder is any folder with Hydra's `.hydra/config.yaml`; `run.json` (written by every
command) says which command made it and whether it completed. Each run is classified from its
saved config: a `train` run's method is HER (reset.alpha = 0) or "<contact> LeaPER" (the contact
model of the plan it reset from, read from the plan's metadata when the plan was given by path).
Runs that did not complete, or lack an artifact their command always writes, are kept as
`problems` so a report lists them instead of dropping them or counting them as failures.
"""

from __future__ import annotations

import csv
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

# Artifacts each command always writes when it completes.
REQUIRED = {
    "plan": ("plan.json", "plan.npz"),
    "train": ("metrics.csv", "eval.json"),
    "eval": ("eval.json",),
    "ablate": ("ablation.csv",),
}
CONTACT_LABEL = {"quasistatic": "QS", "weld": "Weld", "dynamic": "Dynamic"}


@dataclass
class Run:
    path: Path
    command: str
    status: str
    config: dict[str, Any]
    problems: list[str] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)  # run.json: command, status, wall_s, ...

    @property
    def wall_s(self) -> float | None:
        """Wall time of the command (run.json), None when it did not record one."""
        w = self.info.get("wall_s")
        return float(w) if w is not None else None

    @property
    def env(self) -> str:
        return str(self.config.get("env", {}).get("name", "?"))

    @property
    def seed(self) -> int | None:
        return self.config.get("seed")

    @property
    def unsolved_plan(self) -> bool:
        """A `leaper plan` run whose search ended without a solution (it writes no plan by design)."""
        return self.command == "plan" and self.status == "failed" and self.info.get("error_type") == "PlanningFailed"

    @property
    def ok(self) -> bool:
        return not self.problems

    def json(self, name: str) -> dict[str, Any]:
        return json.loads((self.path / name).read_text())

    def metrics(self) -> list[dict[str, float]]:
        with open(self.path / "metrics.csv", newline="") as f:
            return [{k: _num(v) for k, v in row.items()} for row in csv.DictReader(f)]

    @property
    def method(self) -> str:
        """HER, QS LeaPER or Weld LeaPER (train runs); the controller (eval runs); the contact model (plan runs)."""
        if self.command == "train":
            reset = self.config.get("reset", {})
            if float(reset.get("alpha", 0.0)) == 0.0:
                return "HER"
            contact = self._plan_contact() or self.config.get("planner", {}).get("contact", "quasistatic")
            return f"{CONTACT_LABEL.get(contact, contact)} LeaPER"
        if self.command == "eval":
            return str(self.config.get("controller", {}).get("name", "?"))
        if self.command == "plan":
            return str(self.config.get("planner", {}).get("contact", "?"))
        return self.command

    def _plan_contact(self) -> str | None:
        plan = self.config.get("reset", {}).get("plan")
        candidates = [Path(plan).with_suffix(".json")] if plan else []
        candidates.append(self.path / "plan.json")  # a train run may keep a copy of the plan it used
        for c in candidates:
            try:
                return json.loads(c.read_text()).get("contact")
            except (OSError, json.JSONDecodeError):
                continue
        return None


def _num(v: str) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def load_run(folder: Path) -> Run:
    folder = Path(folder)
    problems: list[str] = []
    try:
        config = yaml.safe_load((folder / ".hydra" / "config.yaml").read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        config, problems = {}, [f"unreadable .hydra/config.yaml ({exc})"]
    try:
        info = json.loads((folder / "run.json").read_text())
        command, status = info.get("command", "?"), info.get("status", "?")
    except (OSError, json.JSONDecodeError):
        info = {}
        overrides = folder / ".hydra" / "hydra.yaml"
        command = _command_from_hydra(overrides)
        status = "unknown (no run.json)"
    unsolved = command == "plan" and status == "failed" and info.get("error_type") == "PlanningFailed"
    if status != "completed" and not unsolved:  # a search that ran out of time is a result (unsolved), not a broken run
        problems.append(f"status {status}")
    for name in REQUIRED.get(command, ()) if not unsolved else ():
        if not (folder / name).is_file():
            problems.append(f"missing {name}")
    return Run(folder, command, status, config, problems, info)


def _command_from_hydra(path: Path) -> str:
    try:
        return str(yaml.safe_load(path.read_text())["hydra"]["job"]["name"])
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return "?"


def find_runs(paths: list[str | Path]) -> list[Run]:
    """Every run folder at or below the given paths (sweep folders, run folders, or parents of both)."""
    found: dict[Path, Run] = {}
    for p in map(Path, paths):
        for cfg in sorted(p.rglob(".hydra/config.yaml")) if p.is_dir() else []:
            folder = cfg.parent.parent.resolve()
            found.setdefault(folder, load_run(folder))
    return sorted(found.values(), key=lambda r: natural_key(str(r.path)))


def natural_key(text: str) -> list:
    """Sort key that orders sweep jobs 2_... before 10_... (numbers compared as numbers)."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text)]


def display_path(path: Path) -> str:
    """A run's path as a report shows it: relative to the working folder when below it (portable docs)."""
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)
