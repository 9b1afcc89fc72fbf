"""`leaper train`: DDPG + HER with planned episodic resets (LeaPER).

Examples:
  leaper train                                              # LeaPER (alpha 0.5) on Env 1, 5000 episodes
  leaper train env=env2 reset=her seed=3                    # vanilla HER
  leaper train reset.plan=outputs/plan/<date>/<time>/plan.npz train.episodes=2000
  leaper train train.resume=true hydra.run.dir=<run folder> # continue a killed run
"""

import sys

from leaper.cli.common import hydra_command
from leaper.config import TrainCommand


def work(cfg: TrainCommand, run_dir):
    from leaper.learning.train import train

    return train(cfg, run_dir)


_hydra_main = hydra_command("train", TrainCommand, work)


def main(argv: list[str]) -> None:
    try:
        _hydra_main(argv)
    except KeyboardInterrupt as exc:
        # Ctrl-C or SIGTERM: the job has saved checkpoints/last.pt, marked run.json interrupted and
        # said how to resume; exit with the shell's status for that signal (130, 143), no traceback.
        sys.exit(128 + getattr(exc, "signum", 2))
