"""`leaper train train.resume=true hydra.run.dir=<run> [overrides]`: continue a run with its own config.

The run's saved job config (`.hydra/config.yaml`, or the latest `.hydra/resume-<k>/config.yaml` of
an earlier resume) becomes the primary config, through Hydra's own mechanisms (`--config-dir` and
`--config-name`), so only the overrides given now change anything; what they change is printed.
Hydra writes this attempt's config to `.hydra/resume-<k>/`, and the original `.hydra/config.yaml`
stays as it was.
"""

from __future__ import annotations

import atexit
import shutil
import sys
import tempfile
from dataclasses import asdict
from pathlib import Path

from leaper.cli.common import INFO_FLAGS
from leaper.errors import ArtifactError, ConfigError

RESUMED_CONFIG = "resumed_run"
# The config groups of `leaper train` (conf/<group>/): a resumed run keeps the options it composed.
CONFIG_GROUPS = ("env", "planner", "reset", "agent", "method")


def _overrides(argv: list[str]):
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        return OverridesParser.create().parse_overrides([a for a in argv if not a.startswith("-")])
    except Exception:
        return None  # the normal validation reports the syntax error


def resume_folders(run: Path) -> list[tuple[int, Path]]:
    """The run's earlier resumes, `.hydra/resume-<k>/`, in order."""
    found = [(p.name.split("-", 1)[1], p) for p in (run / ".hydra").glob("resume-*")]
    return sorted((int(k), p) for k, p in found if k.isdigit())


def saved_config(run: Path) -> Path:
    """The config the run last ran with: its latest resume's, else the original `.hydra/config.yaml`."""
    latest = [p / "config.yaml" for _, p in resume_folders(run) if (p / "config.yaml").is_file()]
    return latest[-1] if latest else run / ".hydra" / "config.yaml"


def resume_argv(argv: list[str]) -> list[str]:
    """argv unchanged unless it resumes one run; then argv that composes from the run's saved config."""
    if "-m" in argv or "--multirun" in argv or any(a.split("=", 1)[0] in INFO_FLAGS for a in argv):
        return argv  # sweep jobs continue through train.auto_resume; information flags run nothing
    parsed = _overrides(argv)
    if parsed is None:
        return argv
    values = {o.key_or_group: o.value() for o in parsed if not o.is_sweep_override()}
    if values.get("train.resume") is not True:
        return argv
    if "hydra.run.dir" not in values:
        raise ConfigError("train.resume=true needs hydra.run.dir=<the run folder to continue>")
    run = Path(str(values["hydra.run.dir"]))
    config = saved_config(run)
    from omegaconf import OmegaConf

    saved = OmegaConf.load(config) if config.is_file() else None
    # a seeds=[...] run continues each seed from its own seed_<k>/checkpoints/last.pt
    seeds = saved.get("seeds") if saved is not None else None
    for last in [run / f"seed_{s}" / "checkpoints" / "last.pt" for s in seeds] if seeds else [run / "checkpoints" / "last.pt"]:
        if not last.is_file():
            raise ArtifactError(f"train.resume=true but {last} does not exist; pass hydra.run.dir=<the run folder to continue>")
    if saved is None:
        raise ArtifactError(f"train.resume=true: {config} is missing, so the run's own settings are unknown; "
                            "start a new run with train.resume_from=<its checkpoints/last.pt> and the settings you want")
    kept = []
    for o in parsed:
        key = o.key_or_group
        if key.startswith("hydra") and key != "hydra.run.dir":
            continue
        node = OmegaConf.select(saved, key.lstrip("+~"), default=None)
        if "." not in key and (OmegaConf.is_dict(node) or key in CONFIG_GROUPS):  # env=env2, reset=her, method=...: a config group
            raise ConfigError(f"{o.input_line}: a resumed run keeps its config groups ({key} is one); override single keys "
                              f"(e.g. train.episodes=...) or start a new run")
        if key != "hydra.run.dir":
            kept.append(o.input_line)
    folder = Path(tempfile.mkdtemp(prefix="leaper-resume-"))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    # The copy gains the keys the schema has and the saved config lacks (a run saved before they existed), at
    # their defaults, so that an override of one (agent.n_step=3) is an override and not an unknown key.
    OmegaConf.save(with_new_keys(saved), folder / f"{RESUMED_CONFIG}.yaml")
    k = 1 + max((k for k, _ in resume_folders(run)), default=0)
    new = ["--config-dir", str(folder), "--config-name", RESUMED_CONFIG, f"hydra.run.dir={run}",
           f"hydra.output_subdir=.hydra/resume-{k}", "hydra.job.name=train", *kept]
    report_changes(run, config, new)
    return new


def with_new_keys(saved):
    """The saved config plus every key of today's TrainCommand it lacks, at its default (nothing else changes)."""
    from omegaconf import OmegaConf

    from leaper.config import TrainCommand, flatten

    out = saved.copy()
    for key, value in flatten(asdict(TrainCommand())).items():
        top = key.split(".", 1)[0]
        if top != "env" and OmegaConf.select(out, key, default="__missing__") == "__missing__":  # a scene's keys are the scene's
            OmegaConf.update(out, key, value, force_add=True)
    return out


def report_changes(run: Path, config: Path, argv: list[str]) -> None:
    """Print which settings the resume changes against the saved config."""
    from omegaconf import OmegaConf

    from leaper.cli.common import typed_jobs
    from leaper.config import TrainCommand, flatten, to_typed

    before = flatten(asdict(to_typed(OmegaConf.load(config), TrainCommand)))
    after = flatten(asdict(typed_jobs("train", TrainCommand, argv)[0]))
    changed = [f"{k} {before.get(k)!r} -> {after.get(k)!r}" for k in sorted(before.keys() | after.keys())
               if before.get(k) != after.get(k) and k != "train.resume"]
    print(f"leaper train: resuming {run} with its saved config ({config.relative_to(run)}, kept as it is); "
          + (f"changed: {', '.join(changed)}" if changed else "no setting changed"), file=sys.stderr)

