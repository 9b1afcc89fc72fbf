# leaper eval: success rate of a controller under randomised physics. Writes eval.json, eval.rrd, rollouts.mcap.
defaults:
  - env: env1              # scene: env1 | env2 | env3
  - planner: pcrrt         # used by open_loop/ilqr when plan= is not given (cached plan)
  - controller: policy     # policy | open_loop | ilqr
  - _self_
eval:
  episodes: 100            # evaluation episodes
  num_envs: 8              # environments stepped as a batch
  randomise: ${env.randomisation.enabled}  # randomised physics: follows env.randomisation.enabled (one knob); set
                           # eval.randomise=true|false to override it for this evaluation (leaper eval says so)
  obs_noise: ${env.obs_noise.enabled}      # observation noise: follows env.obs_noise.enabled; eval.obs_noise overrides it
  action_delay: 0          # apply each action this many control steps late (robustness beyond the paper)
  record_episodes: 100     # at most this many episodes are drawn in eval.rrd and written to rollouts.mcap
  start: S                 # S: episodes start from the task's start distribution (the paper's test). plan: episode i
                           # starts at rest in plan state i mod n (controller=policy; the train run's plan.npz or plan=),
                           # and eval.json gets by_start_index: from which plan states the policy succeeds
checkpoint: null           # controller=policy: a run folder of leaper train or a checkpoint file
plan: null                 # controller=open_loop|ilqr: a plan.npz (default: the cached plan of env + planner)
seed: 1000                 # evaluation seed, distinct from training seeds: episode i draws start and physics from (seed, i)
plan_seed: 0               # planner seed of the cached plan used when plan= is not given
cache_dir: outputs/plan_cache  # plan cache (shared with leaper plan)
hydra:
  help:
    header: |-
      leaper eval: success rate of a controller (policy, open-loop plan, iLQR tracking) under randomised physics.
      Overrides: key=value (see Config below); groups: group=option.
    footer: |-
      Examples:
        leaper eval controller=policy checkpoint=outputs/train/<date>/<time>
        leaper eval controller=open_loop plan=outputs/plan/<date>/<time>/plan.npz eval.episodes=100
        leaper eval -m controller=open_loop,ilqr env=env1,env2,env3
        leaper eval --config-dir ~/my_scenes env=mine checkpoint=<its train run> env.randomisation.enabled=false

      Run folder: hydra.run.dir=<dir>; sweeps: -m with hydra/launcher=joblib|submitit_local|slurm|ray.
      Powered by Hydra (https://hydra.cc). Use --hydra-help to view Hydra specific help.
  run:
    dir: outputs/eval/${now:%Y-%m-%d}/${now:%H-%M-%S}   # the run folder; choose it with hydra.run.dir=<dir>
  sweep:
    dir: outputs/multirun/eval/${now:%Y-%m-%d}/${now:%H-%M-%S}   # one folder per sweep
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}   # one folder per job, named by its overrides
  job:
    name: eval              # job name in Hydra's logs
    chdir: false           # stay in the launch folder; artifacts go to the run folder explicitly
    config:
      override_dirname:
        exclude_keys: [reset.plan, checkpoint, plan, hydra.run.dir, hydra.sweep.dir, cache_dir]
