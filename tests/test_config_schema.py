"""The configuration is Hydra-native: typed schemas in the ConfigStore, each default in one place,
YAML options that extend a schema and set only what they change, one shared Hydra config."""

from pathlib import Path

import pytest
import yaml
from omegaconf import OmegaConf

import leaper.conf
from leaper.cli.common import compose_jobs
from leaper.config import SCHEMAS, AblateCommand, EvalCommand, PlanCommand, TrainCommand, flatten
from leaper.errors import ConfigError

CONF = Path(leaper.conf.__file__).parent
COMMANDS = {"plan": PlanCommand, "train": TrainCommand, "eval": EvalCommand, "ablate": AblateCommand}
BASES = {group: name for (group, name) in SCHEMAS if group is not None}


def defaults_of(path: Path) -> list:
    return yaml.safe_load(path.read_text()).get("defaults", [])


@pytest.mark.parametrize("command", COMMANDS)
def test_each_primary_config_starts_from_its_schema_and_the_shared_hydra_config(command):
    defaults = defaults_of(CONF / f"{command}.yaml")
    assert defaults[:2] == [f"{command}_schema", "common/hydra"]
    hydra = compose_jobs(command, [])[0].hydra
    assert hydra.job.name == command
    assert hydra.run.dir.startswith(f"outputs/{command}/") and hydra.sweep.dir.startswith(f"outputs/multirun/{command}/")


@pytest.mark.parametrize("option", sorted(str(p.relative_to(CONF)) for g in BASES for p in (CONF / g).glob("*.yaml")))
def test_each_group_option_extends_its_groups_schema(option):
    group = option.split("/")[0]
    base = {"env/cartpole.yaml": "base_cartpole"}.get(option, "base_scene" if group == "env" else BASES[group])
    assert defaults_of(CONF / option)[:1] == [base], f"{option} must start its defaults list with {base}"


def test_the_scenes_set_only_what_is_their_own_and_the_rest_comes_from_the_base_scene():
    own = {"name", "cubes", "walls", "goal", "horizon", "obs_velocities"}  # the layout, and what its learner observes (Env 3)
    for env in ("env1", "env2", "env3"):
        text = yaml.safe_load((CONF / "env" / f"{env}.yaml").read_text())
        assert set(text) - {"defaults"} <= own, env
        composed = compose_jobs("plan", [f"env={env}"])[0]
        base = flatten(OmegaConf.to_container(OmegaConf.structured(SCHEMAS[("env", "base_scene")])))
        scene = flatten(OmegaConf.to_container(composed.env))
        set_here = flatten({k: v for k, v in text.items() if k != "defaults"})
        for key, value in scene.items():
            assert value == set_here.get(key, base[key]), (env, key)  # each value from the file or else the base: one place


def test_the_dataclass_defaults_are_what_a_bare_command_composes():
    """No value is defined twice: what `leaper train` composes is the schema's default unless an option sets it."""
    composed = flatten(OmegaConf.to_container(compose_jobs("train", [])[0], resolve=False))
    schema = flatten(OmegaConf.to_container(OmegaConf.structured(TrainCommand)))
    env1 = flatten({"env": {k: v for k, v in yaml.safe_load((CONF / "env" / "env1.yaml").read_text()).items() if k != "defaults"}})
    differ = {k for k in schema if not k.startswith("hydra") and composed[k] != schema[k]}
    assert differ <= set(env1), differ


@pytest.mark.parametrize("override, message", [
    ("env.horizon=abc", "env.horizon=abc: Value 'abc' of type 'str' could not be converted to Integer"),
    ("train.episodes=1.5", "train.episodes=1.5: Value '1.5' of type 'float' could not be converted to Integer"),
    ("agent.hiden=3", "agent.hiden: unknown key; did you mean agent.hidden?"),
    ("env=base_scene", "env.name: missing; a scene file sets name, cubes.others and goal.position"),
    ("env=cartpole", "env=cartpole: CartPole is the `leaper ablate` study's env"),
    ("env=env9", "env=env9: unknown option; available: cartpole, env1, env2, env3"),
])
def test_hydra_checks_types_and_keys_while_composing_in_one_line(override, message):
    from leaper.cli.common import typed_jobs

    with pytest.raises(ConfigError) as exc:
        typed_jobs("train", TrainCommand, [override])
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_a_scene_file_with_a_bad_key_or_value_is_refused_naming_the_file(tmp_path):
    from leaper.cli.common import typed_jobs

    (tmp_path / "env").mkdir()
    scene = tmp_path / "env" / "mine.yaml"
    body = "defaults: [base_scene, _self_]\nname: mine\ngoal: {position: [0.5, 0.6]}\ncubes:\n"
    scene.write_text(body + "  otherz: [[0.3, 0.3, 0.0], [0.7, 0.5, 0.0]]\n")
    with pytest.raises(ConfigError, match=r"env.cubes.otherz \(in env/mine.yaml\): unknown key; did you mean env.cubes.others\?"):
        typed_jobs("plan", PlanCommand, ["--config-dir", str(tmp_path), "env=mine"])
    scene.write_text(body + "  others: [[0.3, 0.3, 0], [0.7, 0.5, 0.0]]\n")  # an int in a row of numbers (omegaconf#1054) is a float
    cfg = typed_jobs("plan", PlanCommand, ["--config-dir", str(tmp_path), "env=mine"])[0]
    assert cfg.env.cubes.others[0] == [0.3, 0.3, 0.0] and isinstance(cfg.env.cubes.others[0][2], float)
    scene.write_text(body + "  others: [[0.3, 0.3, 0.0], [0.7, 0.5, 0.0]]\n")
    cfg = typed_jobs("plan", PlanCommand, ["--config-dir", str(tmp_path), "env=mine"])[0]
    assert cfg.env.name == "mine" and cfg.env.horizon == 50 and len(cfg.env.hand.boxes) == 3  # the rest from the base scene


def test_a_scene_file_may_choose_its_planner_and_the_command_line_still_wins(tmp_path):
    """RRT often misses 60 s round Env 3's wall on a loaded machine, so its scene file chooses KPIECE1 (300 s); a user's scene can too."""
    from leaper.cli.common import typed_jobs

    for command, schema in (("plan", PlanCommand), ("train", TrainCommand), ("eval", EvalCommand)):
        planner = lambda *argv: typed_jobs(command, schema, list(argv))[0].planner  # noqa: E731
        assert (planner("env=env3").algorithm, planner("env=env3").time_limit) == ("kpiece", 300.0), command
        assert (planner("env=env1").algorithm, planner("env=env2").algorithm) == ("rrt", "rrt"), command
        assert planner("env=env3", "planner=pcrrt").algorithm == "rrt", command  # the command line wins
        assert planner("env=env3", "planner.time_limit=20").time_limit == 20.0, command
    assert [j.planner.algorithm for j in typed_jobs("train", TrainCommand, ["-m", "method=her,weld_leaper", "env=env3"])] == ["kpiece"] * 2
    (tmp_path / "env").mkdir()
    (tmp_path / "env" / "mine.yaml").write_text(
        "defaults:\n  - base_scene\n  - override /planner@_global_.planner: kpiece\n  - _self_\n"
        "name: mine\ngoal: {position: [0.5, 0.6]}\ncubes:\n  others: [[0.3, 0.3, 0.0], [0.7, 0.5, 0.0]]\n")
    assert typed_jobs("plan", PlanCommand, ["--config-dir", str(tmp_path), "env=mine"])[0].planner.algorithm == "kpiece"


def test_the_papers_three_methods_are_one_group_to_sweep_over():
    from leaper.cli.common import typed_jobs

    jobs = typed_jobs("train", TrainCommand, ["-m", "method=her,qs_leaper,weld_leaper", "env=env2"])
    assert [(j.env.name, j.reset.alpha, j.planner.contact) for j in jobs] == [
        ("env2", 0.0, "quasistatic"), ("env2", 0.2, "quasistatic"), ("env2", 0.2, "weld")]  # Env 2's own alpha (below)
    bare = typed_jobs("train", TrainCommand, [])[0]
    assert typed_jobs("train", TrainCommand, ["method=qs_leaper"])[0] == bare  # the default is QS LeaPER
    assert typed_jobs("train", TrainCommand, ["method=her", "reset.alpha=0.3"])[0].reset.alpha == 0.3  # the command line wins
    with pytest.raises(ConfigError, match=r"method=mine: unknown option; available: her, qs_leaper, weld_leaper"):
        typed_jobs("train", TrainCommand, ["method=mine"])


def test_a_scene_may_set_leapers_reset_settings_and_her_and_the_command_line_are_untouched(tmp_path):
    """conf/reset/scene/<reset>_<env>.yaml is merged over the reset option when it exists: Env 2's LeaPER alpha is 0.2
    (the alpha study: docs/results.md), Env 1's and Env 3's the reset option's 0.5, HER's stays 0 on every scene."""
    from leaper.cli.common import typed_jobs

    alpha = lambda *argv: typed_jobs("train", TrainCommand, list(argv))[0].reset.alpha  # noqa: E731
    assert [alpha(f"env={e}") for e in ("env1", "env2", "env3")] == [0.5, 0.2, 0.5]
    assert [alpha("env=env2", f"method={m}") for m in ("her", "qs_leaper", "weld_leaper")] == [0.0, 0.2, 0.2]
    assert alpha("env=env2", "reset=her") == 0.0
    assert alpha("env=env2", "reset.alpha=0.5") == 0.5  # the command line wins
    assert [j.reset.alpha for j in typed_jobs("train", TrainCommand, ["-m", "env=env1,env2"])] == [0.5, 0.2]
    # a user's scene with its own file, from the user's config dir
    from tests.scene_files import write_scene

    write_scene(tmp_path, "mine")
    mine = ["--config-dir", str(tmp_path), "env=mine"]
    assert alpha(*mine) == 0.5
    (tmp_path / "reset" / "scene").mkdir(parents=True)
    (tmp_path / "reset" / "scene" / "leaper_mine.yaml").write_text("alpha: 0.3\nplan_sampling: frontier\n")
    job = typed_jobs("train", TrainCommand, mine)[0]
    assert (job.reset.alpha, job.reset.plan_sampling) == (0.3, "frontier")
    assert alpha(*mine, "method=her") == 0.0
    (tmp_path / "reset" / "scene" / "leaper_mine.yaml").write_text("alpah: 0.3\n")  # a typo is refused, naming the key
    with pytest.raises(ConfigError, match="alpah"):
        typed_jobs("train", TrainCommand, mine)


def test_env3_learns_with_velocities_and_five_step_returns_for_every_method_and_a_scene_may_set_its_learner(tmp_path):
    """Env 3's scene observes velocities (env.obs_velocities) and conf/agent/scene/env3.yaml gives its critic 5-step
    returns, for HER as for LeaPER (the measured Env 3 defaults: docs/results.md); Env 1 and Env 2 keep the paper's
    16-d one-step learner; the command line wins; a user's scene may bring agent/scene/<name>.yaml, checked by the schema."""
    from leaper.cli.common import typed_jobs

    learner = lambda *argv: [(j.agent.n_step, j.env.obs_velocities) for j in typed_jobs("train", TrainCommand, list(argv))]  # noqa: E731
    assert [learner(f"env={e}")[0] for e in ("env1", "env2", "env3")] == [(1, False), (1, False), (5, True)]
    assert learner("-m", "env=env3", "method=her,qs_leaper,weld_leaper") == [(5, True)] * 3
    assert learner("env=env3", "agent.n_step=1", "env.obs_velocities=false") == [(1, False)]  # the paper's learner
    assert learner("-m", "env=env1,env3") == [(1, False), (5, True)]
    from tests.scene_files import write_scene

    write_scene(tmp_path, "mine")
    mine = ["--config-dir", str(tmp_path), "env=mine"]
    assert learner(*mine) == [(1, False)]
    (tmp_path / "agent" / "scene").mkdir(parents=True)
    (tmp_path / "agent" / "scene" / "mine.yaml").write_text("n_step: 3\n")
    assert learner(*mine) == learner(*mine, "method=her") == [(3, False)]
    (tmp_path / "agent" / "scene" / "mine.yaml").write_text("n_stpe: 3\n")  # a typo is refused, naming the key
    with pytest.raises(ConfigError, match="n_stpe"):
        typed_jobs("train", TrainCommand, mine)
