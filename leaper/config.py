"""Top-level typed configs of the commands, their registration with Hydra, and the one conversion from a DictConfig.

Every default lives in one place: the dataclasses (these and `leaper/*/config.py`). They are
registered in Hydra's ConfigStore (`register_schemas`): each command's primary config
(`conf/<command>.yaml`) starts its defaults list with `<command>_schema`, and each config group's
YAML with its group's `base_*` schema, so Hydra checks types and unknown keys while composing and a
YAML file holds only what its option changes. `to_typed` then converts the composed config to the
dataclasses and runs each part's `validate()` (ranges, cross-field checks), turning every problem
into a one-line `ConfigError` that names the key. Library code receives these dataclasses, never a
DictConfig.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import Any, Sequence, TypeVar

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import MissingMandatoryValue, OmegaConfBaseException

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
    seed: int = 0  # OMPL's RNG seed: the same seed in a fresh process gives the same plan
    progress: bool = True  # show elapsed time, tree size and best goal distance while planning
    cache_dir: str = "outputs/plan_cache"  # plans cached by a hash of the scene (as the planner sees it), planner config and seed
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
    seed: int = 0  # seeds torch, numpy, the envs and the planner
    # Several seeds in one process (leaper/learning/seeds.py): seeds=[0,1,2,3] trains the runs seed=0 ... seed=3
    # would, side by side, one run folder per seed (<run>/seed_<k>/); `seed` is then not used.
    seeds: list[int] | None = None
    cache_dir: str = "outputs/plan_cache"  # plan cache (shared with leaper plan)
    serve: bool = False  # serve train.rrd live (gRPC) so a Rerun viewer can attach while training
    progress: bool = True  # progress bar with episodes, success rate and steps/s

    def validate(self) -> "TrainCommand":
        check_seed("seed", self.seed)
        if self.seeds is not None:
            if not self.seeds:
                raise ConfigError("seeds=[]: give the seeds to train, e.g. seeds=[0,1,2], or leave seeds out for one seed")
            if min(self.seeds) < 0:  # as check_seed, for the list
                raise ConfigError(f"seeds={list(self.seeds)}: seeds must be integers >= 0, e.g. seeds=[0,1,2]")
            if len(set(self.seeds)) != len(self.seeds):
                raise ConfigError(f"seeds={list(self.seeds)}: a seed appears twice; each seed is one run")
            if self.train.resume_from:
                raise ConfigError("train.resume_from with seeds=[...]: resume the whole run with train.resume=true "
                                  "hydra.run.dir=<its folder> (each seed continues from its own seed_<k>/checkpoints/last.pt)")
            if self.train.seed_update in ("stacked", "threads") and (self.agent.update != "fused" or self.agent.compile):
                raise ConfigError(f"train.seed_update={self.train.seed_update} needs agent.update=fused and "
                                  "agent.compile=false (or train.seed_update=sequential)")
            if self.serve:
                raise ConfigError("serve=true with seeds=[...]: live serving streams one run; each seed writes "
                                  "its own seed_<k>/train.rrd to open afterwards")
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
    checkpoint: str | None = None  # controller=policy: a run folder of leaper train, a checkpoint file or a policy.pt
    plan: str | None = None  # controller=open_loop|ilqr: a plan.npz (default: the cached plan of env + planner)
    seed: int = 1000  # evaluation seed, distinct from training seeds: episode i draws start and physics from (seed, i)
    cache_dir: str = "outputs/plan_cache"  # plan cache (shared with leaper plan)
    plan_seed: int = 0  # planner seed of the cached plan used when plan= is not given
    progress: bool = True  # a line per batch of eval.num_envs episodes: episodes done, successes, elapsed minutes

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
    seed: int = 0  # first training seed (torch, numpy, envs)

    def validate(self) -> "AblateCommand":
        check_seed("seed", self.seed)
        return self


SCHEMAS = {
    # (group, name): node. A primary config names `<command>_schema` first in its defaults list; a group's
    # YAML option names its group's base first (`defaults: [base_scene, _self_]`).
    (None, "plan_schema"): PlanCommand,
    (None, "train_schema"): TrainCommand,
    (None, "eval_schema"): EvalCommand,
    (None, "ablate_schema"): AblateCommand,
    ("env", "base_scene"): EnvConfig,
    ("env", "base_cartpole"): CartPoleConfig,
    ("planner", "base_planner"): PlannerConfig,
    ("reset", "base_reset"): ResetConfig,
    ("agent", "base_agent"): AgentConfig,
    ("controller", "base_controller"): ControllerConfig,
}


def register_schemas() -> None:
    """Store the schemas in Hydra's ConfigStore (idempotent; done on import of this module, which leaper.conf imports)."""
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    for (group, name), node in SCHEMAS.items():
        cs.store(group=group, name=name, node=node)


register_schemas()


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
    return f"{key}: {text}" if key and key not in text else text


def env_kind_message(ablate: bool, name) -> str:
    """conf/env holds rearrangement scenes and CartPole; each command takes only its kind: the one-line refusal."""
    if ablate:
        return f"env={name}: leaper ablate runs the CartPole study only; use env=cartpole (the default)"
    return f"env={name}: CartPole is the `leaper ablate` study's env; this command needs a scene (env=env1|env2|env3 or your own)"


def to_typed(cfg: DictConfig, schema: type[T]) -> T:
    """Merge a composed Hydra config into a command schema and validate every part."""
    data = OmegaConf.to_container(cfg, resolve=True)
    data.pop("hydra", None)
    check_env_kind(data, schema)
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), data)
        obj = OmegaConf.to_object(merged)
    except MissingMandatoryValue as exc:  # a `???` of a base schema that the scene (or the command line) must set
        key = getattr(exc, "full_key", "") or ""
        raise ConfigError(f"{key}: missing; a scene file sets name, cubes.others and goal.position (see conf/env/env1.yaml), "
                          f"or give {key}=<value>") from None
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
    if (schema is AblateCommand) != (name == "cartpole"):
        raise ConfigError(env_kind_message(schema is AblateCommand, name))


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
    problem = PushingModel.start_problem(scene, planner)
    if problem is not None:
        raise ConfigError(problem)


def scene_config(scene: str | Path = "env1", overrides: Sequence[str] = ()) -> EnvConfig:
    """The typed, validated EnvConfig of a shipped scene (`env1`) or of a user's scene file.

    A file is composed exactly as `leaper plan --config-dir DIR env=NAME` composes it: a file at
    `DIR/env/NAME.yaml` is used in place (its defaults list may name siblings or shipped scenes);
    a file elsewhere is composed from a temporary `env/` folder holding a copy of it.
    """
    import shutil
    import tempfile

    from leaper.compose import compose_typed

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
