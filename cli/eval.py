"""`leaper eval`."""

from leaper.cli.common import hydra_command
from leaper.config import EvalCommand
from leaper.errors import LeaperError


def work(cfg: EvalCommand, run_dir):
    raise LeaperError("leaper eval is not built yet (issue #5)")


main = hydra_command("eval", EvalCommand, work)
