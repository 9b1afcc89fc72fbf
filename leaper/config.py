"""Top-level typed configs of the commands, and the one conversion from Hydra's DictConfig.

Library code receives these dataclasses, never a DictConfig. `to_typed` merges the composed
config into the schema (types checked, unknown keys refused) and runs each part's `validate()`,
turning every problem into a one-line `ConfigError` that names the key.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import Any, Sequence, TypeVar

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from leaper.ablation.config import AblationConfig
from leaper.control.config import ControllerConfig, EvalConfig
from leaper.envs.cartpole import CartPoleConfig
from leaper.envs.config import EnvConfig
from leaper.errors import ConfigError
from leaper.learning.config import AgentConfig, ResetConfig, TrainConfig
from leaper.planning.config import PlannerConfig


@dataclass
class PlanCommand:
    env: EnvConfig = field(default_factory=EnvConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    seed: int = 0
    progress: bool = True  # show elapsed time, tree size and best goal distance while planning
    cache_dir: str = "outputs/plan_cache"  # where plans are cached by content hash
    rerun_tree_max: int = 20000  # at most this many search-tree edges go into plan.rrd

    def validate(self) -> "PlanCommand":
        check_seed("seed", self.seed)
        check_scene(self.env)
        check_planner_start(self.env, self.planner)
        return self


@dataclass
class TrainCommand:
    env: EnvConfig = field(default_factory=EnvConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    reset: ResetConfig = field(default_factory=ResetConfig)
    agent: AgentConfig = field(default_factory=AgentConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    seed: int = 0
    cache_dir: str = "outputs/plan_cache"
    serve: bool = False  # serve train.rrd live (gRPC) so a Rerun viewer can attach while training
    progress: bool = True

    def validate(self) -> "TrainCommand":
        check_seed("seed", self.seed)
        for key in ("uniform", "optimal"):  # ResetConfig serves the CartPole study too, where these are defined
            if getattr(self.reset, key) > 0:
                raise ConfigError(f"reset.{key}={getattr(self.reset, key):g}: {key} resets exist only in the CartPole study "
                                  "(`leaper ablate`); leaper train mixes plan states (reset.alpha) with the start distribution S")
        check_scene(self.env)
        if self.reset.alpha > 0 and not self.reset.plan:  # the job plans (or reads the plan cache) first
            check_planner_start(self.env, self.planner)
        return self


@dataclass
class EvalCommand:
    env: EnvConfig = field(default_factory=EnvConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    checkpoint: str | None = None
    plan: str | None = None
    seed: int = 1000
    cache_dir: str = "outputs/plan_cache"
    plan_seed: int = 0  # planner seed of the cached plan used when plan= is not given

    def validate(self) -> "EvalCommand":
        check_seed("seed", self.seed)
        check_seed("plan_seed", self.plan_seed)
        check_scene(self.env)
        if self.controller.name != "policy" and self.plan is None:  # the cached plan, made if missing
            check_planner_start(self.env, self.planner)
        return self


@dataclass
class AblateCommand:
    # The reset mixture is not a key here: the study sets it per panel and ratio (leaper.ablation.mixtures).
    env: CartPoleConfig = field(default_factory=CartPoleConfig)
    agent: AgentConfig = field(default_factory=AgentConfig)
    ablate: AblationConfig = field(default_factory=AblationConfig)
    seed: int = 0

    def validate(self) -> "AblateCommand":
        check_seed("seed", self.seed)
        return self


def check_seed(key: str, seed: int) -> None:
    if seed < 0:  # numpy's SeedSequence and OMPL take only non-negative seeds
        raise ConfigError(f"{key}={seed}: seeds must be integers >= 0, e.g. {key}=0")


def check_scene(env: EnvConfig) -> None:
    """The scene's x_I and goal, checked before any run folder (a bad layout otherwise fails after, or plans in vain)."""
    from leaper.errors import InvalidStateError
    from leaper.scene import Scene

    try:
        Scene.from_config(env)
    except InvalidStateError as exc:
        raise ConfigError(f"{exc}; fix the poses (env.hand.start, env.cubes.target, env.cubes.others) in the scene file") from None


T = TypeVar("T")


def _one_line(exc: Exception) -> str:
    msg = getattr(exc, "msg", None) or str(exc)
    key = getattr(exc, "full_key", None)
    lines = [ln.strip() for ln in str(msg).splitlines() if ln.strip() and not ln.strip().startswith(("full_key", "object_type"))]
    text = "; ".join(lines)
    if "(int) is incompatible with type hint 'float'" in text:
        text += " (write a float such as 0.0, not 0)"
    return f"{key}: {text}" if key and key not in text else text


def to_typed(cfg: DictConfig, schema: type[T]) -> T:
    """Merge a composed Hydra config into a command schema and validate every part."""
    data = OmegaConf.to_container(cfg, resolve=True)
    data.pop("hydra", None)
    check_env_kind(data, schema)
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), data)
        obj = OmegaConf.to_object(merged)
    except OmegaConfBaseException as exc:
        raise ConfigError(f"bad config: {_one_line(exc)}") from None
    validate(obj)
    return obj


def check_env_kind(data: dict, schema: type) -> None:
    """conf/env holds rearrangement scenes and CartPole; each command takes only its kind.

    Without this check a mismatch surfaces as a schema error about some key of the other kind.
    """
    env = data.get("env")
    if not isinstance(env, dict) or not any(f.name == "env" for f in fields(schema)):
        return
    name = env.get("name")
    if schema is AblateCommand and name != "cartpole":
        raise ConfigError(f"env={name}: leaper ablate runs the CartPole study only; use env=cartpole (the default)")
    if schema is not AblateCommand and name == "cartpole":
        raise ConfigError("env=cartpole: CartPole is the `leaper ablate` study's env; this command needs env=env1|env2|env3")


def validate(obj) -> None:
    """Run `validate()` on every nested config dataclass that has one."""
    for f in fields(obj):
        v = getattr(obj, f.name)
        if is_dataclass(v):
            validate(v)
    if hasattr(obj, "validate"):
        obj.validate()


def check_planner_start(env: EnvConfig, planner: PlannerConfig) -> None:
    """x_I as the planner sees it (planner.clearance keeps cubes off the walls): refused now, not after the run folder."""
    from leaper.planning.physics import PushingModel
    from leaper.scene import Scene

    scene = Scene(env)
    problem = PushingModel(scene, planner.contact, planner.substeps, planner.clearance).problem(list(scene.x_I.reshape(-1)))
    if problem is not None:
        raise ConfigError(f"the start configuration x_I of {scene.name} is invalid for the planner: {problem} "
                          f"(planner.clearance={planner.clearance:g} m); move the bodies in the scene file or lower planner.clearance")


def scene_config(scene: str | Path = "env1", overrides: Sequence[str] = ()) -> EnvConfig:
    """The typed, validated EnvConfig of a shipped scene (`env1`) or of a user's scene file.

    A file is composed exactly as `leaper plan --config-dir DIR env=NAME` composes it: a file at
    `DIR/env/NAME.yaml` is used in place (its defaults list may name siblings or shipped scenes);
    a file elsewhere is composed from a temporary `env/` folder holding a copy of it.
    """
    import shutil
    import tempfile

    from leaper.cli.common import compose_typed

    path = Path(scene)
    if path.suffix not in (".yaml", ".yml"):
        return compose_typed("plan", PlanCommand, [f"env={scene}", *overrides]).env
    if not path.is_file():
        raise ConfigError(f"scene file {path} does not exist; give a YAML file like conf/env/env1.yaml")
    if path.parent.name == "env":
        return compose_typed("plan", PlanCommand, ["--config-dir", str(path.parent.parent), f"env={path.stem}", *overrides]).env
    with tempfile.TemporaryDirectory(prefix="leaper-scene-") as tmp:
        (Path(tmp) / "env").mkdir()
        shutil.copyfile(path, Path(tmp) / "env" / f"{path.stem}.yaml")
        return compose_typed("plan", PlanCommand, ["--config-dir", tmp, f"env={path.stem}", *overrides]).env


def flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    """A nested config dict as flat `a.b.c: value` pairs (for comparing configs key by key)."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out
