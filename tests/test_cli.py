"""The `leaper` command line: dispatcher, help, and validation that fails fast, in one line,
with a non-zero exit and no run folder."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

LEAPER = [str(Path(sys.executable).with_name("leaper"))]  # the console script this environment installed
REPO = Path(__file__).resolve().parents[1]


def run(args, cwd, timeout=120):
    env = {**os.environ, "HYDRA_FULL_ERROR": "0"}
    return subprocess.run(LEAPER + args, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


def test_help_lists_the_subcommands(tmp_path):
    r = run(["--help"], tmp_path)
    assert r.returncode == 0
    for cmd in ("plan", "train", "eval", "ablate", "report"):
        assert f"  {cmd} " in r.stdout


@pytest.mark.parametrize("cmd", ["plan", "train", "eval", "ablate"])
def test_command_help_shows_its_config_groups(tmp_path, cmd):
    r = run([cmd, "--help"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "Configuration groups" in r.stdout
    if cmd != "ablate":
        groups = dict(ln.split(": ", 1) for ln in r.stdout.split("== Config ==")[0].splitlines() if ": " in ln)
        assert {"env1", "env2", "env3"} <= {o.rstrip("*") for o in groups["env"].split(", ")}
    listed = r.stdout.split("== Config ==")[0]
    assert "base_" not in listed and "common:" not in listed  # schemas and shared settings are not choices
    assert ("controller: " in listed) == (cmd == "eval")  # only the command's own groups


def test_command_help_marks_the_chosen_options_and_lists_a_users_scenes(tmp_path):
    (tmp_path / "env").mkdir()
    (tmp_path / "env" / "mine.yaml").write_text("defaults: [base_scene, _self_]\nname: mine\n")
    r = run(["train", "--config-dir", str(tmp_path), "env=env2", "method=her", "--help"], tmp_path)
    assert r.returncode == 0, r.stderr
    groups = dict(ln.split(": ", 1) for ln in r.stdout.split("== Config ==")[0].splitlines() if ": " in ln)
    assert groups["env"].split(", ") == ["cartpole", "env1", "env2*", "env3", "mine"]
    assert groups["method"] == "her*, qs_leaper, weld_leaper" and groups["reset"] == "her*, leaper"
    assert groups["reset/scene@reset"] == "leaper_env2"  # a scene's own LeaPER reset settings: not HER's
    r = run(["train", "env=env2", "--help"], tmp_path)
    groups = dict(ln.split(": ", 1) for ln in r.stdout.split("== Config ==")[0].splitlines() if ": " in ln)
    assert groups["reset/scene@reset"] == "leaper_env2*"  # LeaPER on Env 2 takes Env 2's alpha 0.2


@pytest.mark.parametrize(
    "args, expected",
    [
        (["train", "reset.alpha=1.5"], "reset.alpha=1.5: must be a probability in [0, 1]"),
        (["train", "env=env9"], "env=env9: unknown option; available: "),
        (["train", "train.episodes=-1"], "train.episodes=-1: must be a positive integer"),
        (["train", "train.episode=3"], "train.episode: unknown key; did you mean train.episodes?"),
        (["train", "+train.episode=3"], "train.episode"),
        (["train", "train.episodes=many"], "train.episodes"),
        (["plan", "planner.contact=sticky"], "planner.contact='sticky': must be one of quasistatic, weld, dynamic"),
        (["plan", "planner.time_limit=0"], "planner.time_limit=0.0: must be > 0"),
        (["train", "planner.attempts=0"], "planner.attempts=0: must be >= 1"),
        (["plan", "planner.select=longest"], "planner.select='longest': must be one of steps, progress"),
        (["plan", "planner.progress_fraction=1"], "planner.progress_fraction=1.0: must be in (0, 1)"),
        (["eval", "controller=mpc"], "controller=mpc: unknown option"),
        (["train", "-m", "reset.alpha=0,0.5,3"], "reset.alpha=3.0"),
        (["train", "seed=[1,2"], "bad override syntax"),
        (["frobnicate"], "unknown command 'frobnicate'"),
        (["plan", "seed=-1"], "seed=-1: seeds must be integers >= 0, e.g. seed=0"),
        (["train", "seed=-1"], "seed=-1: seeds must be integers >= 0"),
        (["eval", "plan_seed=-2"], "plan_seed=-2: seeds must be integers >= 0"),
        (["plan", "env.goal.position=[0.5,1.2]"], "env.goal.position=[0.5, 1.2] of scene env1 is off the table [0, 1] x [0, 0.8]"),
        (["train", "env=env2", "env.cubes.others=[[0.5,0.42,0.0],[0.61,0.47,0.0]]"], "cube2 overlaps a wall; fix the poses"),
        (["plan", "env=env2", "env.cubes.others=[[0.4,0.33,0.0],[0.76,0.58,-0.2]]"],
         "invalid for the planner: a cube within planner.clearance of a wall (planner.clearance=0.02 m)"),
        (["plan", "planner.rim=true", "env.cubes.others=[[0.3,0.785,0.0],[0.7,0.2,0.0]]"],
         "a cube within planner.clearance of the table's rim (planner.clearance=0.02 m, planner.rim=true); move the bodies "
         "in the scene file or lower planner.clearance or set planner.rim=false"),
        (["train", "reset.uniform=0.2"], "reset.uniform=0.2: uniform resets exist only in the CartPole study (`leaper ablate`)"),
        (["train", "reset.optimal=0.1"], "reset.optimal=0.1: optimal resets exist only in the CartPole study"),
        (["train", "-m", "seed=0,-1"], "seed=-1"),
        (["train", "train.resume=true"], "train.resume=true needs hydra.run.dir=<the run folder to continue>"),
        (["plan", "--config-dir", "/no/such/folder", "env=mine"], "--config-dir /no/such/folder: no such folder"),
        (["train", "env.cubes.others=[[0.39,0.38,zero],[0.61,0.47,-0.2]]"], "env.cubes.others[0]: expected numbers, got [0.39, 0.38, 'zero']"),
        (["eval", "env=env2", "controller=policy", f"checkpoint={REPO / 'policies' / 'env2.pt'}", "env.obs_velocities=true"],
         "was trained with env.obs_velocities=false (16-d observations); pass env.obs_velocities=false"),
    ],
)
def test_bad_input_fails_in_one_line_without_a_run_folder(tmp_path, args, expected):
    r = run(args, tmp_path)
    assert r.returncode != 0
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    assert expected in lines[0]
    assert not (tmp_path / "outputs").exists()
    assert not (tmp_path / "multirun").exists()


def test_the_wheel_ships_cli_and_configs(tmp_path):
    """Build a wheel, install it into a fresh venv (reusing the heavy deps), run `leaper` from there."""
    repo = Path(__file__).resolve().parents[1]
    dist = tmp_path / "dist"
    subprocess.run([sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(dist), str(repo)],
                   check=True, capture_output=True, timeout=300)
    (wheel,) = dist.glob("leaper-*.whl")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "--no-deps", "--quiet", str(wheel)], check=True, timeout=300)
    # Reuse the heavy dependencies of this environment: a .pth line puts its site-packages on the
    # path (after the new venv's own, and without running its .pth files, so the editable finder of
    # the checkout stays off). Added after the install so pip never sees the checkout's leaper.
    import sysconfig

    new_site = next((venv / "lib").glob("python3*/site-packages"))
    (new_site / "_leaper_test_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    # Run from an empty folder with the repo off sys.path: only the installed wheel can answer.
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    work = tmp_path / "elsewhere"
    work.mkdir()
    site = subprocess.run([str(py), "-c", "import leaper, leaper.conf, leaper.cli; print(leaper.__file__)"],
                          cwd=work, capture_output=True, text=True, env=env, timeout=60)
    assert site.returncode == 0, site.stderr
    assert str(repo) not in site.stdout  # the installed copy, not the checkout (editable install shadowing)
    r = subprocess.run([str(venv / "bin" / "leaper"), "--help"], cwd=work, capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0 and "train" in r.stdout
    code = (
        "from leaper.cli.common import compose_typed\n"
        "from leaper.config import PlanCommand, TrainCommand, EvalCommand, AblateCommand\n"
        "for name, schema in [('plan', PlanCommand), ('train', TrainCommand), ('eval', EvalCommand), ('ablate', AblateCommand)]:\n"
        "    cfg = compose_typed(name, schema, [])\n"
        "    print(name, type(cfg).__name__)\n"
        "for env in ('env1', 'env2', 'env3'):\n"
        "    compose_typed('train', TrainCommand, ['env=' + env])\n"
    )
    r = subprocess.run([str(py), "-c", code], cwd=work, capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "train TrainCommand" in r.stdout and "ablate AblateCommand" in r.stdout
