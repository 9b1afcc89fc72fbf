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
