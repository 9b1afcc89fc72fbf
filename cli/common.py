"""What every Hydra command shares: validation before work, the run folder's status, one-line errors.

Flow of `leaper <cmd> <overrides>`:
1. `prevalidate` composes the config of every job the command line describes (one, or each job of
   a `-m` sweep) and converts it to the command's typed schema. A bad value, an unknown option or
   a misspelt key fails here, in about a second, before Hydra creates any run folder.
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


def _job_overrides(argv: list[str]) -> list[list[str]]:
    """The override list of every job that Hydra would launch for this command line."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    overrides = [a for a in argv if not a.startswith("-")]
    parsed = OverridesParser.create().parse_overrides(overrides)  # syntax errors surface here
    if not ("-m" in argv or "--multirun" in argv):
        return [overrides]
    # Launcher, sweeper and other hydra/* choices do not change the job's own config.
    parsed = [o for o in parsed if not o.key_or_group.startswith("hydra")]
    return [job for batch in BasicSweeper.split_arguments(parsed, None) for job in batch]


def compose_typed(config_name: str, schema: type, overrides: list[str]):
    """Compose one job's config with Hydra's compose API and convert it to `schema`."""
    from hydra import compose, initialize_config_module
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from leaper.config import to_typed

    GlobalHydra.instance().clear()
    try:
        with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
            cfg = compose(config_name=config_name, overrides=[o for o in overrides if not o.startswith("hydra")])
    except (HydraException, OmegaConfBaseException, ValueError) as exc:
        raise ConfigError(_hydra_message(exc, schema)) from None
    finally:
        GlobalHydra.instance().clear()
    return to_typed(cfg, schema)


def _hydra_message(exc: Exception, schema: type | None = None) -> str:
    """Hydra's multi-line composition errors, folded into one line that still names the fix."""
    import re

    text = " ".join(ln.strip() for ln in str(exc).splitlines() if ln.strip())
    missing = re.search(r"Could not find '([\w/]+)/([^']+)'", text)
    if missing and getattr(exc, "options", None):
        group, choice = missing.groups()
        return f"{group}={choice}: unknown option; available: {', '.join(exc.options)}"
    unknown = re.search(r"Could not override '([^']+)'", text)
    if unknown:
        key = unknown.group(1)
        hint = _closest_key(key, schema) if schema is not None else None
        return f"{key}: unknown key" + (f"; did you mean {hint}?" if hint else "; see `--cfg job` for the keys")
    return text.replace("Available options in", "; available in")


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


def prevalidate(config_name: str, schema: type, argv: list[str]) -> None:
    if any(a in INFO_FLAGS for a in argv):
        return
    try:
        jobs = _job_overrides(argv)
    except Exception as exc:  # the override grammar itself (an unbalanced bracket, a bad sweep)
        raise ConfigError(f"bad override syntax: {_hydra_message(exc)}".replace(" See https://", " (see https://") + ")") from None
    for job in jobs:
        compose_typed(config_name, schema, job)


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


def hydra_command(command: str, schema: type, work: Callable[[Any, Path], Any]) -> Callable[[list[str]], None]:
    """Build the entry point of a Hydra command that runs `work(typed_config, run_dir)`."""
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
            prevalidate(command, schema, argv)
        except LeaperError as exc:
            fail(command, exc)
        sys.argv = [f"leaper {command}", *argv]
        _app()

    return main
