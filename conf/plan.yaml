# leaper plan: PC-RRT from the scene's x_I to its goal region. Writes plan.npz, plan.json, plan.rrd, plan.mcap.
defaults:
  - env: env1              # scene: env1 | env2 | env3
  - planner: pcrrt         # planner settings (planner.contact=quasistatic|weld|dynamic)
  - _self_
seed: 0                    # OMPL's RNG seed: the same seed in a fresh process gives the same plan
progress: true             # print elapsed time, tree size and best goal distance while planning
cache_dir: outputs/plan_cache  # plans cached by a hash of scene + planner config + seed
rerun_tree_max: 20000      # at most this many search-tree edges are drawn in plan.rrd
hydra:
  help:
    header: |-
      leaper plan: PC-RRT: OMPL kinodynamic planning through a 2-D pymunk physics model (quasistatic or weld contact).
      Overrides: key=value (see Config below); groups: group=option.
    footer: |-
      Examples:
        leaper plan env=env2 planner.contact=weld seed=3
        leaper plan env=env3 planner.algorithm=kpiece planner.time_limit=120
        leaper plan -m env=env1,env2,env3 planner.contact=quasistatic,weld seed=0,1,2 hydra/launcher=joblib
        leaper plan --config-dir ~/my_scenes env=mine planner.contact=weld   # your scene: ~/my_scenes/env/mine.yaml

      Run folder: hydra.run.dir=<dir>; sweeps: -m with hydra/launcher=joblib|submitit_local|slurm|ray.
      Powered by Hydra (https://hydra.cc). Use --hydra-help to view Hydra specific help.
  run:
    dir: outputs/plan/${now:%Y-%m-%d}/${now:%H-%M-%S}   # the run folder; choose it with hydra.run.dir=<dir>
  sweep:
    dir: outputs/multirun/plan/${now:%Y-%m-%d}/${now:%H-%M-%S}   # one folder per sweep
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}   # one folder per job, named by its overrides
  job:
    name: plan              # job name in Hydra's logs
    chdir: false           # stay in the launch folder; artifacts go to the run folder explicitly
    config:
      override_dirname:
        exclude_keys: [reset.plan, checkpoint, plan, hydra.run.dir, hydra.sweep.dir, cache_dir]
