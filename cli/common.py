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

from leaper.compose import CONFIG_MODULE, compose_jobs, compose_typed, group_choices, typed_jobs  # noqa: F401  (the commands' and tests' entry to it)
from leaper.errors import LeaperError
from leaper.io import write_json_atomic  # noqa: F401  (re-exported for the commands)

# Hydra flags that print information instead of running a job.
INFO_FLAGS = ("--help", "-h", "--hydra-help", "--info", "-i", "--cfg", "-c", "--shell-completion", "-sc", "--version")


def fail(command: str, exc: LeaperError) -> None:
    print(f"leaper {command}: error: {exc}", file=sys.stderr)
    sys.exit(exc.exit_code)


def run_script(main: Callable[[], Any]) -> None:
    """A benchmark script's entry: `main()`, with a user's error (a missing --plan file, a bad override) as one
    line on stderr and the error's exit code, as the `leaper` commands answer it; a bug keeps its traceback."""
    try:
        code = main()
    except LeaperError as exc:
        print(f"{Path(sys.argv[0]).name}: error: {exc}", file=sys.stderr)
        sys.exit(exc.exit_code)
    sys.exit(code if isinstance(code, int) else 0)  # main's exit status, where it returns one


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
    # A group placed at another package is keyed group@package (train's `reset/scene@reset`, the scene's own reset
    # settings, chosen as ${reset}_${env}): it is listed under that key, the one a command line overrides.
    keys = {key.split("@")[0]: key for key in choices}
    lines = []
    for group in sorted(hydra.list_all_config_groups()):
        key = keys.get(group)
        if key is None or group == "hydra" or group.startswith(("hydra/", "common")):
            continue
        options = group_choices(sorted(hydra.config_loader.get_group_options(group)))
        lines.append(f"{key}: " + ", ".join(o + ("*" if choices.get(key) == o else "") for o in options))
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
