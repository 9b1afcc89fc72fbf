# leaper eval: success rate of a controller under randomised physics. Writes eval.json, eval.rrd, rollouts.mcap.
# Every key's default and comment: leaper/config.py and leaper/*/config.py (`--cfg job` prints them all).
defaults:
  - eval_schema           # the typed schema (leaper/config.py): every key, its type and default
  - common/hydra          # run and sweep folders shared by every command (conf/common/hydra.yaml)
  - planner: pcrrt         # used by open_loop/ilqr when plan= is not given (cached plan)
  - env: env1              # scene: env1 | env2 | env3; after planner, so a scene may choose its planner (env3 does)
  - controller: policy     # policy | open_loop | ilqr
  - _self_
hydra:
  job:
    name: eval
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

      Run folder: hydra.run.dir=<dir>; sweeps: -m with hydra/launcher=parallel|local|slurm|ray_cluster (conf/hydra/launcher/).
      Powered by Hydra (https://hydra.cc). Use --hydra-help to view Hydra specific help.
