"""One commands layer: run folders, artifacts and recordings are written by leaper.cli's jobs; the
library packages take typed configs, return results and never import the viz package."""

import ast
from pathlib import Path

import leaper

LIBRARY = Path(leaper.__file__).parent


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):  # function-level (lazy) imports included
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


def test_no_library_module_imports_viz_or_the_commands():
    offenders = {}
    for path in LIBRARY.rglob("*.py"):
        if path.relative_to(LIBRARY).parts[0] == "viz":
            continue
        bad = {m for m in imported_modules(path) if m.startswith(("leaper.viz", "leaper.cli", "rerun", "mcap"))}
        if bad:
            offenders[str(path.relative_to(LIBRARY))] = sorted(bad)
    assert offenders == {}


def test_no_library_module_draws_figures():
    """Figures are drawn by leaper.viz (report figures, the CartPole panels), called by the commands."""
    drawing = {str(p.relative_to(LIBRARY)) for p in LIBRARY.rglob("*.py") if p.relative_to(LIBRARY).parts[0] != "viz"
               and any(m.startswith("matplotlib") for m in imported_modules(p))}
    assert drawing == set()


def test_each_hydra_command_has_its_job_in_the_commands_layer():
    import leaper.cli

    cli = Path(leaper.cli.__file__).parent
    for command in ("plan", "train", "eval", "ablate"):
        assert (cli / f"{command}_job.py").is_file(), command
        assert f"leaper.cli.{command}_job" in imported_modules(cli / f"{command}.py")
