# leaper train: DDPG + HER in MuJoCo with planned episodic resets (LeaPER). Defaults: LeaPER on Env 1.
# Every key's default and comment: leaper/config.py and leaper/*/config.py (`--cfg job` prints them all).
defaults:
  - train_schema           # the typed schema (leaper/config.py): every key, its type and default
  - common/hydra          # run and sweep folders shared by every command (conf/common/hydra.yaml)
  - planner: pcrrt         # used when reset.plan is not given: the plan is made (or found in the cache) first
  - env: env1              # scene: env1 | env2 | env3; after planner, so a scene may choose its planner (env3 does)
  - reset: leaper          # reset distribution: leaper (alpha 0.5) | her (alpha 0)
  - agent: ddpg_her        # learner hyperparameters
  - method: null           # method=her|qs_leaper|weld_leaper: the paper's three methods as one choice (conf/method/)
  - optional reset/scene@reset: ${reset}_${env}  # a scene's own reset settings (conf/reset/scene/): Env 2's LeaPER alpha 0.2
  - optional agent/scene@agent: ${env}  # a scene's own learner settings, every method (conf/agent/scene/): Env 3's n_step 5
  - _self_
hydra:
  job:
    name: train
  help:
    header: |-
      leaper train: DDPG + HER in MuJoCo with planned episodic resets (LeaPER, Algorithm 1 of the paper).
      Overrides: key=value (see Config below); groups: group=option.
    footer: |-
      Examples:
        leaper train                                   # LeaPER (alpha 0.5) on Env 1, 5000 episodes
        leaper train env=env2 reset=her seed=3             # vanilla HER baseline
        leaper train -m seed=0,1,2,3 reset.alpha=0,0.5 hydra/launcher=parallel

      Run folder: hydra.run.dir=<dir>; sweeps: -m with hydra/launcher=parallel|local|slurm|ray_cluster (conf/hydra/launcher/).
      Powered by Hydra (https://hydra.cc). Use --hydra-help to view Hydra specific help.
