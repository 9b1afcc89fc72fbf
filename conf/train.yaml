# leaper train: DDPG + HER in MuJoCo with planned episodic resets (LeaPER). Defaults: LeaPER on Env 1.
defaults:
  - env: env1              # scene: env1 | env2 | env3
  - planner: pcrrt         # used when reset.plan is not given: the plan is made (or found in the cache) first
  - reset: leaper          # reset distribution: leaper (alpha 0.5) | her (alpha 0)
  - agent: ddpg_her        # learner hyperparameters
  - _self_
train:
  episodes: 5000           # training episodes in total
  num_envs: 2              # environments stepped as a batch (episodes per collection round)
  eval_every: 100          # evaluate the deterministic policy every this many training episodes
  eval_episodes: 20        # episodes per periodic evaluation (from S, randomised physics)
  final_eval_episodes: 100 # episodes of the final evaluation written to eval.json
  checkpoint_every: 500    # write checkpoints/last.pt every this many episodes
  resume: false            # continue the run in this run folder from checkpoints/last.pt
seed: 0                    # seeds torch, numpy, the envs and the planner
cache_dir: outputs/plan_cache  # plan cache (shared with leaper plan)
serve: false               # also serve train.rrd live over gRPC so a Rerun viewer can attach
progress: true             # progress bar with episodes, success rate and steps/s
hydra:
  help:
    header: |-
      leaper train: DDPG + HER in MuJoCo with planned episodic resets (LeaPER, Algorithm 1 of the paper).
      Overrides: key=value (see Config below); groups: group=option.
    footer: |-
      Examples:
        leaper train                                   # LeaPER (alpha 0.5) on Env 1, 5000 episodes
        leaper train env=env2 reset=her seed=3             # vanilla HER baseline
        leaper train -m seed=0,1,2,3 reset.alpha=0,0.5 hydra/launcher=joblib

      Run folder: hydra.run.dir=<dir>; sweeps: -m with hydra/launcher=joblib|submitit_local|slurm|ray.
      Powered by Hydra (https://hydra.cc). Use --hydra-help to view Hydra specific help.
  run:
    dir: outputs/train/${now:%Y-%m-%d}/${now:%H-%M-%S}   # the run folder; choose it with hydra.run.dir=<dir>
  sweep:
    dir: outputs/multirun/train/${now:%Y-%m-%d}/${now:%H-%M-%S}   # one folder per sweep
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}   # one folder per job, named by its overrides
  job:
    name: train              # job name in Hydra's logs
    chdir: false           # stay in the launch folder; artifacts go to the run folder explicitly
    config:
      override_dirname:
        exclude_keys: [reset.plan, checkpoint, plan, hydra.run.dir, hydra.sweep.dir, cache_dir]
