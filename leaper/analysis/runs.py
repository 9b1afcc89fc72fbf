"""Finding runs by what they saved, not by folder names.

A run folder is any folder with Hydra's `.hydra/config.yaml` (but for the folder of a `seeds=[...]`
train run, whose seed_<k>/ folders are the runs); `run.json` (written by every command) says which
command made it and whether it completed. Each run is classified from its saved config: a `train`
run's method is HER (reset.alpha = 0) or "<contact> LeaPER" (the contact model of the plan it
reset from, read from the plan's metadata when the plan was given by path).
Train runs of one env whose settings differ in anything but seeds, budgets, evaluation protocol
and bookkeeping (`INERT_KEYS`) get those settings in their method's name, e.g.
"QS LeaPER [agent.action_l2=0.05]": a report never averages runs of different settings together.
Runs that did not complete, or lack an artifact their command always writes, are kept as
`problems` so a report lists them instead of dropping them or counting them as failures.
"""

from __future__ import annotations

import csv
import json
import re
from collections import defaultdict
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

from leaper.config import flatten
from leaper.control.config import ControllerConfig

# Artifacts each command always writes when it completes.
REQUIRED = {
    "plan": ("plan.json", "plan.npz"),
    "train": ("metrics.csv", "eval.json"),
    "eval": ("eval.json",),
    "ablate": ("ablation.csv",),
}
CONTACT_LABEL = {"quasistatic": "QS", "weld": "Weld", "dynamic": "Dynamic"}
# Keys that do not make a train run a different method (the settings table lists budgets and the
# evaluation protocol). env.name groups runs already and the contact model is in the method's name.
# HER runs ignore reset.* and planner.*, runs given reset.plan ignore planner.*, and a key missing
# from a run's config (an older run) is ignored.
# agent.update, agent.compile, train.device and train.seed_update choose how the same updates are computed (tested equal), not what they are.
INERT_KEYS = {"seed", "seeds", "progress", "serve", "cache_dir", "env.name", "env.physics.threads", "planner.time_limit",
              "planner.progress_period", "planner.contact", "agent.update", "agent.compile"} | {f"train.{k}" for k in (
                  "episodes", "eval_every", "eval_episodes", "eval_num_envs", "final_eval_episodes", "checkpoint_every",
                  "record_rollouts", "torch_threads", "resume", "auto_resume", "resume_from", "export_onnx", "device", "seed_update")}


# Settings that name a variant only when they differ between runs of the same method (label_variants).
PER_METHOD_KEYS = ("reset.plan",)
# Eval settings that do not make an evaluation a different protocol, so its runs pool into one cell of the
# controllers' table: which episodes and how many (shards of one evaluation pool), the batch, what is recorded,
# the eval seed (another draw of the same start and physics distributions) and the checkpoint (a LeaPER cell
# pools the policies of several training seeds). Each controller kind reads only its own controller.* keys.
EVAL_INERT_KEYS = {"seed", "progress", "cache_dir", "env.name", "env.physics.threads", "planner.time_limit", "planner.progress_period",
                   "checkpoint", "eval.episodes", "eval.first_episode", "eval.num_envs", "eval.record_episodes"}
# The controller.* keys each controller kind reads (open-loop: its tracking gain; iLQR: all the others).
CONTROLLER_KEYS = {"policy": (), "open_loop": ("tracking_gain",),
                   "ilqr": tuple(f.name for f in fields(ControllerConfig) if f.name not in ("name", "tracking_gain"))}


def method_label(base: str, variant: str) -> str:
    """A train run's method as reports show it: the base method, then its distinguishing settings."""
    return f"{base} [{variant}]" if variant else base


def base_of(method: str) -> str:
    """The base method of a label made by `method_label` ("QS LeaPER [agent.action_l2=0.05]" -> "QS LeaPER")."""
    return method.split(" [", 1)[0]


def variant_of(method: str) -> str:
    """The variant of a label made by `method_label` ("QS LeaPER [agent.action_l2=0.05]" -> "agent.action_l2=0.05"; "" for none)."""
    base = base_of(method)
    return method[len(base) + 2 : -1] if method != base else ""


@dataclass
class Run:
    path: Path
    command: str
    status: str
    config: dict[str, Any]
    problems: list[str] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)  # run.json: command, status, wall_s, ...
    variant: str = ""  # settings that set this run apart from other runs of its env and command (see label_variants)
    by_plan: bool = False  # `leaper report --by-plan`: reset.plan names the plan's content; planner.* is left out
    _metrics: list[dict[str, float]] | None = field(default=None, repr=False, compare=False)
    _json: dict[str, dict[str, Any]] = field(default_factory=dict, repr=False, compare=False)

    @property
    def wall_s(self) -> float | None:
        """Wall time of the command (run.json), None when it did not record one."""
        w = self.info.get("wall_s")
        return float(w) if w is not None else None

    @property
    def env(self) -> str:
        return str(self.config.get("env", {}).get("name", "?"))

    @property
    def command_line(self) -> str:
        """The command that made the run, from Hydra's saved overrides (`.hydra/overrides.yaml`), then each resume's
        (`.hydra/resume-<k>/overrides.yaml`, written by `train.resume=true`): what a reader types to repeat it."""
        lines = []
        for folder in [self.path / ".hydra", *sorted((self.path / ".hydra").glob("resume-*"), key=lambda p: natural_key(p.name))]:
            try:
                overrides = yaml.safe_load((folder / "overrides.yaml").read_text()) or []
            except (OSError, yaml.YAMLError):
                continue
            lines.append(" ".join(["leaper", self.command, *(str(o) for o in overrides)]))
        return "; then ".join(lines) if lines else "?"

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
        """A JSON artifact of the run (eval.json, plan.json), parsed once per Run: a report reads eval.json for the
        variant labels, the success table and the settings table. Shared between callers: read it, do not edit it."""
        if name not in self._json:
            self._json[name] = json.loads((self.path / name).read_text())
        return self._json[name]

    def metrics(self) -> list[dict[str, float]]:
        """metrics.csv's rows, read once per Run (a report asks for them per table and figure). Copies: callers may edit."""
        if self._metrics is None:
            with open(self.path / "metrics.csv", newline="") as f:
                self._metrics = [{k: _num(v) for k, v in row.items()} for row in csv.DictReader(f)]
            learned = self._plan_learned() if self._metrics and "plan_learned" not in self._metrics[0] else {}
            for row in self._metrics:  # runs that predate metrics.csv's plan_learned: count it from plan_states.csv
                if row["episodes"] in learned:
                    row["plan_learned"] = learned[row["episodes"]]
        return [dict(row) for row in self._metrics]

    def _plan_learned(self) -> dict[float, float]:
        """Per evaluation, the plan states whose estimate in plan_states.csv is >= LEARNED (`curriculum.learned`)."""
        from leaper.learning.curriculum import LEARNED

        if not (self.path / "plan_states.csv").is_file():
            return {}
        learned: dict[float, float] = defaultdict(float)
        with open(self.path / "plan_states.csv", newline="") as f:
            for row in csv.DictReader(f):
                learned[_num(row["episodes"])] += _num(row["success_estimate"]) >= LEARNED
        return learned

    @property
    def method(self) -> str:
        """HER, QS LeaPER or Weld LeaPER (train runs, with their variant); the controller (eval runs);
        the contact model (plan runs)."""
        if self.command in ("train", "eval"):
            return method_label(self.base_method, self.variant)
        return self.base_method

    @property
    def base_method(self) -> str:
        if self.command == "train":
            if self.is_her:
                return "HER"
            contact = self._plan_contact() or self.config.get("planner", {}).get("contact", "quasistatic")
            return f"{CONTACT_LABEL.get(contact, contact)} LeaPER"
        if self.command == "eval":
            return str(self.config.get("controller", {}).get("name", "?"))
        if self.command == "plan":
            return str(self.config.get("planner", {}).get("contact", "?"))
        return self.command

    @property
    def is_her(self) -> bool:
        return float(self.config.get("reset", {}).get("alpha", 0.0)) == 0.0

    def settings(self) -> dict[str, str]:
        """The train (or eval) run's config as flat `key: value` strings, less what cannot make it a different
        method (or evaluation protocol)."""
        if self.command == "eval":
            return self._eval_settings()
        flat = flatten(self.config)
        given_plan = flat.get("reset.plan")
        out = {}
        for key, value in flat.items():
            if key in INERT_KEYS or key.startswith("hydra."):
                continue
            if (self.is_her and (key.startswith(("reset.", "planner.")))) or ((given_plan or self.by_plan) and key.startswith("planner.")):
                continue
            out[key] = self._plan_label() if key == "reset.plan" else setting_text(value)
        return out

    def _eval_settings(self) -> dict[str, str]:
        flat = flatten(self.config)
        try:  # eval.* as run: the saved config keeps `${env...}` interpolations unresolved
            used = self.json("eval.json").get("settings", {})
        except (OSError, ValueError):
            used = {}
        flat.update({f"eval.{k}": v for k, v in used.items()})
        controller = str(flat.get("controller.name", "?"))
        own = CONTROLLER_KEYS.get(controller)  # None: a kind this code does not know, all its keys count
        # A policy's test from S follows no plan; a given plan makes the planner's settings moot.
        plan_free = controller == "policy" and str(flat.get("eval.start", "S")) == "S"
        out = {}
        for key, value in flat.items():
            if key in EVAL_INERT_KEYS or key.startswith("hydra.") or key == "controller.name":
                continue
            if key.startswith("controller.") and own is not None and key.split(".", 1)[1] not in own:
                continue
            if key.startswith("planner.") or key == "plan_seed":
                if plan_free or flat.get("plan"):
                    continue
            if key == "plan" and plan_free:
                continue
            out[key] = setting_text(value)
        return out

    def _plan_label(self) -> str:
        """reset.plan as a label: `planner` when the run planned its own plan, or was given the plan it would have
        planned (see `_plan_is_own`); else the given plan's steps (from the plan.json the run keeps).
        With `by_plan`, the plan the run trained from, by content, however it came to the run."""
        if self.by_plan:
            return self._plan_content_label()
        if not self.config.get("reset", {}).get("plan"):
            return "planner"
        try:
            meta = self.json("plan.json")
        except (OSError, json.JSONDecodeError):
            return Path(str(self.config["reset"]["plan"])).parent.name or "given"
        return "planner" if self._plan_is_own(meta) else f"{meta.get('steps', '?')} steps"

    def _plan_content_label(self) -> str:
        """`<steps> steps #<digest>` of the plan.npz the run keeps: runs that trained from one plan share it, whether
        they planned it or were given it (`Plan.content_hash`: a copy saved again is the same plan)."""
        from leaper.errors import ArtifactError
        from leaper.planning.plan import Plan

        try:
            plan = Plan.load(self.path / "plan.npz")
        except ArtifactError:
            return "no plan.npz"
        return f"{len(plan)} steps #{plan.content_hash()[:8]}"

    def _plan_is_own(self, meta: dict[str, Any]) -> bool:
        """Whether a given plan (its plan.json `meta`) is the one this run would have planned without it: planned
        for the run's env with the run's seed and planner settings, contact model included (less the other INERT_KEYS
        ones, e.g. the time limit).
        Such a run follows the protocol of runs that plan their own (a plan made once by `leaper plan` and shared by
        path), so a report must not tell it apart."""
        planner = meta.get("planner")
        if not isinstance(planner, dict) or meta.get("env") != self.env or meta.get("seed") != self.seed:
            return False
        from dataclasses import asdict

        from leaper.planning.config import PlannerConfig

        inert = INERT_KEYS - {"planner.contact"}
        own = {k: v for k, v in flatten({"planner": self.config.get("planner", {})}).items() if k not in inert}
        # A plan made before a planner setting existed was made as its default does (planner.rim: false).
        used = flatten({"planner": {**asdict(PlannerConfig()), **planner}})
        return bool(own) and all(setting_text(used.get(k)) == setting_text(v) for k, v in own.items())

    def _plan_contact(self) -> str | None:
        """The contact model of the plan the run trained from: the given plan's plan.json, else the run's own copy."""
        plan = self.config.get("reset", {}).get("plan")
        if plan:
            try:
                return json.loads(Path(plan).with_suffix(".json").read_text()).get("contact")
            except (OSError, json.JSONDecodeError):
                pass
        try:  # a train run keeps a copy of the plan it used (parsed once, shared with `_plan_label`)
            return self.json("plan.json").get("contact")
        except (OSError, json.JSONDecodeError):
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


def find_runs(paths: list[str | Path], by_plan: bool = False) -> list[Run]:
    """Every run folder at or below the given paths (sweep folders, run folders, or parents of both). With `by_plan`,
    LeaPER runs are told apart by the plan they trained from (its content) instead of the planner settings that made
    it, so runs of several learner seeds on one plan form one group (a plan-by-seed study, `leaper report --by-plan`)."""
    found: dict[Path, Run] = {}
    for p in map(Path, paths):
        for cfg in sorted(p.rglob(".hydra/config.yaml")) if p.is_dir() else []:
            folder = cfg.parent.parent.resolve()
            found.setdefault(folder, load_run(folder))
    # A `seeds=[...]` train run's folder holds its seeds' run folders (seed_<k>/), found above; it is not a run itself.
    found = {f: r for f, r in found.items() if not (r.command == "train" and r.config.get("seeds"))}
    runs = sorted(found.values(), key=lambda r: natural_key(str(r.path)))
    for run in runs:
        run.by_plan = by_plan
        if by_plan and run.command == "train" and not run.is_her and not (run.path / "plan.npz").is_file():
            run.problems.append("missing plan.npz (--by-plan groups LeaPER runs by it)")
    label_variants(runs)
    return runs


def setting_text(value) -> str:
    """A setting as labels compare it; numbers inside lists as floats, as the scene hash reads them (a scene's
    `0` and `0.0` are one value)."""
    from leaper.scene import as_floats

    return str(as_floats(value)) if isinstance(value, list) else str(value)


def schema_defaults(command: str = "train") -> dict[str, str]:
    """Today's default of every train (or eval) setting, as `settings()` writes values."""
    from dataclasses import asdict

    from omegaconf import OmegaConf

    from leaper.config import EvalCommand, TrainCommand

    if command == "eval":  # resolved: eval.randomise and eval.obs_noise follow the scene's `${env...}` switches
        return {k: setting_text(v) for k, v in flatten(OmegaConf.to_container(OmegaConf.structured(EvalCommand), resolve=True)).items()}
    out = {k: setting_text(v) for k, v in flatten(asdict(TrainCommand())).items()}
    out["reset.plan"] = "planner"  # as Run._plan_label writes "no plan given"
    return out


def label_variants(runs: list[Run]) -> None:
    """Set each train run's `variant`: its values of the settings that differ between train runs of its env;
    and each eval run's: those that differ between eval runs of its env and controller. Of those, a run names the
    ones that differ between runs of its own method, and the ones it sets away from the default (so a method's
    unlabelled runs are at the defaults; runs of different settings never share a label).

    A key that some runs lack (they ran before it existed) varies if another run sets it to anything but
    today's default; the runs at the default are then not labelled with it, so they stay with the older runs
    (which behaved as the default does), and only the runs that set it otherwise are told apart."""
    groups: dict[tuple[str, ...], list[tuple[Run, dict[str, str]]]] = {}
    for run in runs:
        if run.command == "train":
            groups.setdefault(("train", run.env), []).append((run, run.settings()))
        elif run.command == "eval":
            groups.setdefault(("eval", run.env, run.base_method), []).append((run, run.settings()))
    defaults = {c: schema_defaults(c) for c in {key[0] for key in groups}}
    for (command, *_), group in groups.items():
        defaults_of = defaults[command]
        keys = sorted({k for _, s in group for k in s})
        saved = {id(r): set(flatten(r.config)) for r, _ in group}  # what each run's config has at all
        # (settings() also leaves out what a run ignores, e.g. reset.* of HER: that is not "lacking")
        lacking = {k for k in keys if any(k not in saved[id(r)] for r, _ in group)}

        def varies(k, rows):
            values = {s[k] for _, s in rows if k in s}
            return len(values) > 1 or (any(k not in saved[id(r)] for r, _ in rows) and bool(values - {defaults_of.get(k)}))

        varying = [k for k in keys if k not in PER_METHOD_KEYS and varies(k, group)]
        for run, s in group:
            same = [(r, t) for r, t in group if r.base_method == run.base_method]
            # Where the plan came from differs between contact models by construction (each has its own plan),
            # so it names a variant only among runs of the same method.
            own = [k for k in PER_METHOD_KEYS if varies(k, same)]
            # A setting that varies only across methods (QS runs with and without the frontier curriculum beside
            # one Weld run) labels only the runs away from its default: unlabelled means "at the defaults".
            named = [k for k in varying if k in s and (s[k] != defaults_of.get(k) or varies(k, same))]
            run.variant = ", ".join(f"{k}={s[k]}" for k in sorted(named + own)
                                    if k in s and not (k in lacking and s[k] == defaults_of.get(k)))


def natural_key(text: str) -> list:
    """Sort key that orders sweep jobs 2_... before 10_... (numbers compared as numbers)."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text)]


def display_path(path: Path) -> str:
    """A run's path as a report shows it: relative to the working folder when below it (portable docs)."""
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)
