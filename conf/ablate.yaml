# leaper ablate: the CartPole study of reset distributions S, U and O (the paper's motivating example).
defaults:
  - reset: her             # the mixture is set per panel and ratio by the study
  - agent: ddpg_her        # the same learner as leaper train
  - _self_
ablate:
  panels: [b, c, d]        # b: Lambda^{O=0}_{U,S}, c: Lambda^{U=0}_{O,S}, d: Lambda^{S=0.5}_{O,U}
  ratios: [0.0, 0.25, 0.5, 0.75, 1.0]  # mixing ratios swept in each panel
  seeds: 3                 # seeds per setting
  episodes: 300            # training episodes per setting and seed
  eval_every: 25           # KL and success are measured every this many episodes
  eval_episodes: 20        # rollouts per measurement
seed: 0                    # base seed
hydra:
  run:
    dir: outputs/ablate/${now:%Y-%m-%d}/${now:%H-%M-%S}   # the run folder; choose it with hydra.run.dir=<dir>
  sweep:
    dir: outputs/multirun/ablate/${now:%Y-%m-%d}/${now:%H-%M-%S}   # one folder per sweep
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}   # one folder per job, named by its overrides
  job:
    name: ablate              # job name in Hydra's logs
    chdir: false           # stay in the launch folder; artifacts go to the run folder explicitly
    config:
      override_dirname:
        exclude_keys: [reset.plan, checkpoint, plan, hydra.run.dir, hydra.sweep.dir, cache_dir]
