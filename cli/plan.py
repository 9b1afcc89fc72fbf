"""`leaper plan`."""

from leaper.cli.common import hydra_command
from leaper.config import PlanCommand
from leaper.errors import LeaperError


def work(cfg: PlanCommand, run_dir):
    raise LeaperError("leaper plan is not built yet (issue #3)")


main = hydra_command("plan", PlanCommand, work)
