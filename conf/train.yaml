# leaper train: DDPG + HER in MuJoCo with planned episodic resets (LeaPER). Defaults: LeaPER on Env 1.
defaults:
  - env: env1              # scene: env1 | env2 | env3
  - planner: pcrrt         # used when reset.plan is not given: the plan is made (or found in the cache) first
  - reset: leaper          # reset distribution: leaper (alpha 0.5) | her (alpha 0)
  - agent: ddpg_her        # learner hyperparameters
  - _self_
train:
  episodes: 5000           # training episodes in total
  num_envs: 2              # environments stepped as a batch: each cycle plays one episode in each
  updates_per_cycle: 40    # gradient steps (batch agent.batch_size) per cycle: baselines' HER, 40 per 2 episodes
                           # (num_envs=4 halves the updates per episode: ~1.6x faster, ~2x the episodes; README "Training")
  eval_every: 100          # evaluate the deterministic policy every this many training episodes (a metrics.csv row)
  eval_episodes: 20        # episodes per periodic evaluation (from S, randomised physics)
  eval_num_envs: 20        # evaluation environments stepped as a batch
  final_eval_episodes: 100 # episodes of the final evaluation written to eval.json
  final_eval_seed: 1000    # its evaluation seed: leaper eval's default, so leaper eval of the run repeats the same episodes
  checkpoint_every: 500    # write checkpoints/last.pt every this many episodes (and on Ctrl-C)
  record_rollouts: 3       # evaluation rollouts drawn top-down in train.rrd at every evaluation
  torch_threads: 2         # torch intra-op threads (2 = both cores of a CI-like machine; 1 when runs share a machine)
  device: cpu              # where networks update: cpu | cuda (| cuda:N); envs, replay buffer and evaluation stay on the CPU
  resume: false            # continue the run in this run folder (hydra.run.dir=<it>) from checkpoints/last.pt
  auto_resume: true        # a job whose run folder already has checkpoints/last.pt (a requeued Slurm job) continues from it
  resume_from: null        # or continue from this checkpoint file / run folder (its final or last checkpoint)
  export_onnx: true        # write policy.onnx (normalisers + actor) at the end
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
