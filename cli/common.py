"""What every Hydra command shares: validation before work, the run folder's status, one-line errors.

Flow of `leaper <cmd> <overrides>`:
1. `prevalidate` composes the config of every job the command line describes (one, or each job of
   a `-m` sweep), exactly as Hydra will (same search path: `--config-dir`, `hydra.searchpath`), and
   converts it to the command's typed schema. A bad value, an unknown option, a misspelt key, a
   scene whose bodies overlap or leave the table, or a plan or checkpoint of another scene fails
   here, in about a second, before Hydra creates any run folder.
2. Hydra's own `main` then runs the job(s); each job converts its config again (cheap) and calls
   one library function with the typed config and its run folder.
3. The run folder gets `run.json` with `status` running -> completed | failed, so a folder whose
   job died or failed never looks finished (artifacts themselves are written atomically).
"""

from __future__ import annotations

import os
import sys
import time
import traceback
from pathlib import Path
from typing import Any, Callable

from leaper.errors import ConfigError, LeaperError
from leaper.io import write_json_atomic  # noqa: F401  (re-exported for the commands)

CONFIG_MODULE = "leaper.conf"
# Hydra flags that print information instead of running a job.
INFO_FLAGS = ("--help", "-h", "--hydra-help", "--info", "-i", "--cfg", "-c", "--shell-completion", "-sc", "--version")


def fail(command: str, exc: LeaperError) -> None:
    print(f"leaper {command}: error: {exc}", file=sys.stderr)
    sys.exit(exc.exit_code)


def _parse_args(argv: list[str]):
    """The command line as `hydra.main` reads it (Hydra's own argument parser)."""
    from hydra._internal.utils import get_args_parser

    parser = get_args_parser()

    def error(message: str):
        raise ConfigError(f"{message}; see `leaper <command> --help`")

    parser.error = error  # one line instead of argparse's usage block
    return parser.parse_args(argv)


def compose_jobs(command: str, argv: list[str], schema: type | None = None) -> list:
    """The config of every job that `hydra.main` would run for this command line (one, or each job of a `-m` sweep).

    It builds the config search path as Hydra does: the package's configs, then `--config-dir DIR`
    (prepended, exactly as `hydra._internal.utils._run_hydra` does) and `hydra.searchpath=[...]`
    overrides (read by Hydra's config loader); `--config-name` picks the primary config. Each
    sweep job is composed by the loader's own `load_sweep_config`, as launchers do. Returns the
    composed DictConfigs, `hydra` node included.
    """
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra._internal.hydra import Hydra
    from hydra._internal.utils import create_automatic_config_search_path
    from hydra.core.config_search_path import SearchPathQuery
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException
    from hydra.types import RunMode
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    args = _parse_args(argv)
    overrides = list(args.overrides)
    try:
        OverridesParser.create().parse_overrides(overrides)
    except Exception as exc:  # the override grammar itself (an unbalanced bracket, a bad sweep)
        raise ConfigError(f"bad override syntax: {_hydra_message(exc)}".replace(" See https://", " (see https://") + ")") from None
    config_name = args.config_name or command
    search_path = create_automatic_config_search_path(None, None, args.config_path or f"pkg://{CONFIG_MODULE}")
    if args.config_dir is not None:
        config_dir = os.path.abspath(args.config_dir)
        if not os.path.isdir(config_dir):
            raise ConfigError(f"--config-dir {args.config_dir}: no such folder; give the folder that holds env/<name>.yaml")
        search_path.prepend(provider="command-line", path=f"file://{config_dir}", anchor=SearchPathQuery(provider="schema"))
    # A running Hydra app (a user's, composing a leaper scene inside its job) keeps its own instance.
    outer = GlobalHydra.instance().hydra if GlobalHydra.instance().is_initialized() else None
    GlobalHydra.instance().clear()
    try:
        hydra = Hydra.create_main_hydra2(task_name=command, config_search_path=search_path)
        if not args.multirun:
            return [hydra.compose_config(config_name, overrides, run_mode=RunMode.RUN, from_shell=True)]
        master = hydra.compose_config(config_name, overrides, run_mode=RunMode.MULTIRUN, from_shell=True)
        task = OverridesParser.create().parse_overrides(OmegaConf.to_container(master.hydra.overrides.task))
        batches = BasicSweeper.split_arguments(task, None)
        return [hydra.config_loader.load_sweep_config(master, list(job)) for batch in batches for job in batch]
    except (HydraException, OmegaConfBaseException, ValueError) as exc:
        if "is not a subclass of" in str(exc) and "CartPoleConfig" in str(exc):  # the env group holds both kinds
            from leaper.config import env_kind_message

            choice = next((o.split("=", 1)[1] for o in overrides if o.split("=", 1)[0] in ("env", "+env")), None)
            raise ConfigError(env_kind_message(command == "ablate", choice)) from None
        raise ConfigError(_hydra_message(exc, schema)) from None
    finally:
        GlobalHydra.instance().clear()
        if outer is not None:
            GlobalHydra.instance().initialize(outer)


def typed_jobs(command: str, schema: type, argv: list[str]) -> list:
    """`compose_jobs`, each job converted to the command's typed schema (and validated)."""
    from omegaconf import OmegaConf

    from leaper.config import to_typed

    typed = []
    for cfg in compose_jobs(command, argv, schema):
        job = OmegaConf.to_container(cfg, resolve=False)
        job.pop("hydra", None)  # Hydra's own node resolves only inside a running job
        typed.append(to_typed(OmegaConf.create(job), schema))
    return typed


def compose_typed(config_name: str, schema: type, overrides: list[str]):
    """One job's typed config for a list of overrides (and, as on the command line, `--config-dir DIR`)."""
    return typed_jobs(config_name, schema, list(overrides))[0]


def _hydra_message(exc: Exception, schema: type | None = None) -> str:
    """Hydra's multi-line composition errors, folded into one line that still names the fix."""
    import re

    text = " ".join(ln.strip() for ln in str(exc).splitlines() if ln.strip())
    merging = re.match(r"Error merging override (\S+)", text)
    if merging and exc.__cause__ is not None:  # a value the schema's type refuses: say why, as the schema does
        cause = getattr(exc.__cause__, "msg", None) or str(exc.__cause__)
        hint = ""
        if merging.group(1).startswith("seed=[") and schema is not None and "seeds" in getattr(schema, "__dataclass_fields__", {}):
            hint = "; several seeds in one process: seeds=[0,1,...] (a run folder each), or a sweep: -m seed=0,1,..."
        return f"{merging.group(1)}: {_first_line(cause)}{hint}"
    composing = re.match(r"In '([^']+)': (\w+) raised while composing config: (.*?) full_key: (\S+)", text)
    if composing:  # a YAML file's key or value that its schema refuses
        where, kind, message, key = composing.groups()
        if kind == "ConfigKeyError":
            hint = _closest_key(key, schema) if schema is not None else None
            return f"{key} (in {where}.yaml): unknown key" + (f"; did you mean {hint}?" if hint else "")
        return f"{key} (in {where}.yaml): {_first_line(message)}"
    missing = re.search(r"Could not find '([\w/]+)/([^']+)'", text)
    if missing and getattr(exc, "options", None):
        group, choice = missing.groups()
        options = [o for o in exc.options if not o.startswith("base_")]  # the typed schemas are bases, not choices
        return f"{group}={choice}: unknown option; available: {', '.join(options)}"
    unknown = re.search(r"Could not override '([^']+)'", text)
    if unknown:
        key = unknown.group(1)
        hint = _closest_key(key, schema) if schema is not None else None
        return f"{key}: unknown key" + (f"; did you mean {hint}?" if hint else "; see `--cfg job` for the keys")
    return text.replace("Available options in", "; available in")


def _first_line(message: str) -> str:
    return message.strip().splitlines()[0].strip()


def _closest_key(key: str, schema: type) -> str | None:
    import dataclasses
    import difflib

    def keys(cls, prefix=""):
        for f in dataclasses.fields(cls):
            default = f.default_factory() if f.default_factory is not dataclasses.MISSING else None
            if dataclasses.is_dataclass(default):
                yield from keys(type(default), f"{prefix}{f.name}.")
            else:
                yield f"{prefix}{f.name}"

    match = difflib.get_close_matches(key, list(keys(schema)), n=1)
    return match[0] if match else None


def prevalidate(config_name: str, schema: type, argv: list[str], check: Callable[[Any], None] | None = None) -> list:
    """Compose and check every job of the command line before Hydra makes a run folder; returns the typed jobs."""
    if any(a.split("=", 1)[0] in INFO_FLAGS for a in argv):
        return []
    jobs = typed_jobs(config_name, schema, argv)
    for job in jobs:
        if check is not None:
            check(job)
    return jobs


def config_groups_help() -> str:
    """`--help`'s list of config groups: Hydra's own ($APP_CONFIG_GROUPS) less what is not a choice.

    Hydra lists every entry of a group, and ours also hold the typed schemas the options extend
    (`base_*`, registered with the ConfigStore) and the settings every command shares (`common/`);
    neither is meant for `group=option`; nor are the groups of other commands (all share one
    search path), so only the groups of this command's defaults list are shown. The options come
    from the running Hydra, so a user's `--config-dir` scenes are listed; `*` marks this command
    line's choice.
    """
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.hydra_config import HydraConfig

    hydra = GlobalHydra.instance().hydra
    choices = HydraConfig.get().runtime.choices if HydraConfig.initialized() else {}
    lines = []
    for group in sorted(hydra.list_all_config_groups()):
        if group not in choices or group == "hydra" or group.startswith(("hydra/", "common")):
            continue
        options = [o for o in sorted(hydra.config_loader.get_group_options(group)) if not o.startswith("base_")]
        lines.append(f"{group}: " + ", ".join(o + ("*" if choices.get(group) == o else "") for o in options))
    return "\n".join(lines)


def _register_resolvers() -> None:
    from omegaconf import OmegaConf

    OmegaConf.register_new_resolver("leaper_config_groups", config_groups_help, replace=True)


def machine() -> dict[str, Any]:
    """Where a run ran, so a report can say which machine each number came from."""
    import platform

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    return {"host": platform.node(), "cpus": os.cpu_count(), "processor": _cpu_model() or platform.processor() or platform.machine(),
            "platform": platform.platform(), "load_avg_1m_at_start": load}


def _cpu_model() -> str | None:
    try:
        with open("/proc/cpuinfo") as f:
            return next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), None)
    except OSError:
        return None


class RunStatus:
    """`run.json` in the run folder: command, status, timings, error; rewritten atomically."""

    def __init__(self, run_dir: Path, command: str):
        self.path = run_dir / "run.json"
        self.info: dict[str, Any] = {"command": command, "status": "running", "started": time.time(), "pid": os.getpid(),
                                     "machine": machine()}
        self.write()

    def write(self) -> None:
        write_json_atomic(self.path, self.info)

    def finish(self, status: str, **extra: Any) -> None:
        self.info.update(status=status, finished=time.time(), wall_s=time.time() - self.info["started"], **extra)
        self.write()


def hydra_command(command: str, schema: type, work: Callable[[Any, Path], Any],
                  check: Callable[[Any], None] | None = None) -> Callable[[list[str]], None]:
    """Build the entry point of a Hydra command that runs `work(typed_config, run_dir)`.

    `check(typed_config)` runs on every job before any run folder exists: input files (plans,
    checkpoints) are checked there, raising `LeaperError`s.
    """
    import hydra
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from leaper.config import to_typed

    @hydra.main(config_path=f"pkg://{CONFIG_MODULE}", config_name=command, version_base="1.3")
    def _app(cfg) -> Any:
        hc = HydraConfig.get()
        multirun = hc.mode == RunMode.MULTIRUN
        run_dir = Path(hc.runtime.output_dir)
        run_dir.mkdir(parents=True, exist_ok=True)
        status = RunStatus(run_dir, command)
        try:
            typed = to_typed(cfg, schema)
            result = work(typed, run_dir)
        except LeaperError as exc:
            status.finish("failed", error=str(exc), error_type=type(exc).__name__)
            if multirun:
                raise  # Hydra records the failed job and goes on with the others
            fail(command, exc)
        except KeyboardInterrupt:
            status.finish("interrupted")
            raise
        except BaseException as exc:
            status.finish("failed", error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc())
            raise
        status.finish("completed")
        return result

    def main(argv: list[str]) -> None:
        try:
            prevalidate(command, schema, argv, check)
        except LeaperError as exc:
            fail(command, exc)
        sys.argv = [f"leaper {command}", *argv]
        _register_resolvers()
        _app()

    return main
