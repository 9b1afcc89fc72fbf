"""Hydra composition exactly as the `leaper` commands do it, for every caller: the commands' checks
before a run folder exists (`leaper.cli.common.prevalidate`), `leaper.config.scene_config`,
benchmarks and tests.

`compose_jobs` builds the config search path as `hydra.main` would (the package's configs,
`--config-dir DIR`, `hydra.searchpath=[...]`), composes one job or each job of a `-m` sweep, and
folds Hydra's multi-line composition errors into one line that names the fix; `typed_jobs` also
converts each job to the command's typed schema (and validates it).
"""

from __future__ import annotations

import os

from leaper.errors import ConfigError

CONFIG_MODULE = "leaper.conf"


def group_choices(options) -> list[str]:
    """A config group's options that a command line may choose: not the typed schemas (`base_*`,
    registered with the ConfigStore for the options to extend)."""
    return [o for o in options if not o.startswith("base_")]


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
        return f"{group}={choice}: unknown option; available: {', '.join(group_choices(exc.options))}"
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
