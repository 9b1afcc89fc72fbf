# leaper plan: PC-RRT from the scene's x_I to its goal region. Writes plan.npz, plan.json, plan.rrd, plan.mcap.
# Every key's default and comment: leaper/config.py and leaper/*/config.py (`--cfg job` prints them all).
defaults:
  - plan_schema           # the typed schema (leaper/config.py): every key, its type and default
  - common/hydra          # run and sweep folders shared by every command (conf/common/hydra.yaml)
  - planner: pcrrt         # planner settings (planner.contact=quasistatic|weld|dynamic)
  - env: env1              # scene: env1 | env2 | env3; after planner, so a scene may choose its planner (env3 does)
  - _self_
hydra:
  job:
    name: plan
  help:
    header: |-
      leaper plan: PC-RRT: OMPL kinodynamic planning through a 2-D pymunk physics model (quasistatic or weld contact).
      Overrides: key=value (see Config below); groups: group=option.
    footer: |-
      Examples:
        leaper plan env=env2 planner.contact=weld seed=3
        leaper plan env=env3 planner.algorithm=kpiece planner.time_limit=120
        leaper plan -m env=env1,env2,env3 planner.contact=quasistatic,weld seed=0,1,2 hydra/launcher=parallel
        leaper plan --config-dir ~/my_scenes env=mine planner.contact=weld   # your scene: ~/my_scenes/env/mine.yaml

      Run folder: hydra.run.dir=<dir>; sweeps: -m with hydra/launcher=parallel|local|slurm|ray_cluster (conf/hydra/launcher/).
      Powered by Hydra (https://hydra.cc). Use --hydra-help to view Hydra specific help.
