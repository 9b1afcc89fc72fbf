"""`leaper ablate`: the CartPole study (the paper's motivating example).

Examples:
  leaper ablate                                              # panels b, c, d x 4 ratios x 3 seeds (~50 min here beside two training jobs)
  leaper ablate ablate.panels=[d] ablate.ratios=[0,0.1,0.5] ablate.episodes=200
  leaper ablate -m ablate.panel=b,c,d ablate.ratio=0,0.5,1 seed=0,1,2 ablate.seeds=1 ablate.workers=1 hydra/launcher=joblib
  leaper ablate ablate.collect=outputs/multirun/ablate/<date>/<time>   # figures from that sweep's jobs
"""

from leaper.cli.common import hydra_command
from leaper.config import AblateCommand


def work(cfg: AblateCommand, run_dir):
    from leaper.cli.ablate_job import collect, run_study

    if cfg.ablate.collect is not None:
        return collect(cfg.ablate.collect, run_dir)
    return run_study(cfg.env, cfg.agent, cfg.ablate, cfg.seed, run_dir)


main = hydra_command("ablate", AblateCommand, work)
