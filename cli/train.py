"""`leaper train`: DDPG + HER with planned episodic resets (LeaPER).

Examples:
  leaper train                                              # LeaPER (alpha 0.5) on Env 1, 5000 episodes
  leaper train env=env2 reset=her seed=3                    # vanilla HER
  leaper train reset.plan=outputs/plan/<date>/<time>/plan.npz train.episodes=2000
  leaper train train.resume=true hydra.run.dir=<run folder> # continue a killed run with its own config
  leaper train train.resume=true hydra.run.dir=<run folder> train.episodes=8000   # ... and train longer
"""

import sys

from leaper.cli.common import fail, hydra_command
from leaper.cli.resume import resume_argv
from leaper.config import TrainCommand
from leaper.errors import LeaperError


def check(cfg: TrainCommand) -> None:
    """The plan and the checkpoint a job reads, checked against its scene before any run folder exists."""
    from leaper.cli.inputs import check_checkpoint, check_plan

    if cfg.reset.alpha > 0 and cfg.reset.plan:
        check_plan(cfg.reset.plan, cfg.env)
    if cfg.train.resume_from:
        check_checkpoint(cfg.train.resume_from, cfg.env)


def work(cfg: TrainCommand, run_dir):
    from leaper.cli.train_job import train

    return train(cfg, run_dir)


_hydra_main = hydra_command("train", TrainCommand, work, check=check)


def main(argv: list[str]) -> None:
    try:
        argv = resume_argv(argv)
    except LeaperError as exc:
        fail("train", exc)
    try:
        _hydra_main(argv)
    except KeyboardInterrupt as exc:
        # Ctrl-C or SIGTERM: the job has saved checkpoints/last.pt, marked run.json interrupted and
        # said how to resume; exit with the shell's status for that signal (130, 143), no traceback.
        sys.exit(128 + getattr(exc, "signum", 2))
