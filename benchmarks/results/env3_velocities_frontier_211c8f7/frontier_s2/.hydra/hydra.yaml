hydra:
  run:
    dir: outputs/e3nv81front_s2
  sweep:
    dir: outputs/multirun/${hydra.job.name}/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}
  launcher:
    _target_: hydra._internal.core_plugins.basic_launcher.BasicLauncher
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params: null
  help:
    app_name: ${hydra.job.name}
    header: 'leaper train: DDPG + HER in MuJoCo with planned episodic resets (LeaPER,
      Algorithm 1 of the paper).

      Overrides: key=value (see Config below); groups: group=option.'
    footer: "Examples:\n  leaper train                                   # LeaPER\
      \ (alpha 0.5) on Env 1, 5000 episodes\n  leaper train env=env2 reset=her seed=3\
      \             # vanilla HER baseline\n  leaper train -m seed=0,1,2,3 reset.alpha=0,0.5\
      \ hydra/launcher=parallel\n\nRun folder: hydra.run.dir=<dir>; sweeps: -m with\
      \ hydra/launcher=parallel|local|slurm|ray_cluster (conf/hydra/launcher/).\n\
      Powered by Hydra (https://hydra.cc). Use --hydra-help to view Hydra specific\
      \ help."
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option; * marks this command
      line''s choice)


      ${leaper_config_groups:}


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}'
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
      file:
        class: logging.FileHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
  env: {}
  mode: RUN
  searchpath: []
  callbacks: {}
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra.run.dir=outputs/e3nv81front_s2
    - hydra.mode=RUN
    task:
    - env=env3
    - seed=2
    - reset.plan=benchmarks/results/env3_plan_select_08715af/s1/plan.npz
    - reset.plan_sampling=frontier
    - agent.n_step=5
    - env.obs_velocities=true
    - train.torch_threads=1
    - env.physics.threads=1
    - progress=false
  job:
    name: train
    chdir: false
    override_dirname: agent.n_step=5,env.obs_velocities=true,env.physics.threads=1,env=env3,progress=false,reset.plan_sampling=frontier,seed=2,train.torch_threads=1
    id: ???
    num: ???
    config_name: train
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys:
        - reset.plan
        - checkpoint
        - plan
        - hydra.run.dir
        - hydra.sweep.dir
        - cache_dir
        - ablate.collect
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /work/runs-211c8f7
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: leaper.conf
      schema: pkg
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: /work/runs-211c8f7/outputs/e3nv81front_s2
    choices:
      method: null
      agent: ddpg_her
      reset: leaper
      env: env3
      planner: kpiece
      reset/scene@reset: leaper_env3
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: basic
      hydra/output: default
  verbose: false
