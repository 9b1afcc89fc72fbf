"""`leaper ablate`."""

from leaper.cli.common import hydra_command
from leaper.config import AblateCommand
from leaper.errors import LeaperError


def work(cfg: AblateCommand, run_dir):
    raise LeaperError("leaper ablate is not built yet (issue #6)")


main = hydra_command("ablate", AblateCommand, work)
