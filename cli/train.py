"""`leaper train`."""

from leaper.cli.common import hydra_command
from leaper.config import TrainCommand
from leaper.errors import LeaperError


def work(cfg: TrainCommand, run_dir):
    raise LeaperError("leaper train is not built yet (issue #4)")


main = hydra_command("train", TrainCommand, work)
