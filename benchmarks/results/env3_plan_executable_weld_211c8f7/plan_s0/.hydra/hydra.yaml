hydra:
  run:
    dir: outputs/e3weldexec_s0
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
    header: 'leaper plan: PC-RRT: OMPL kinodynamic planning through a 2-D pymunk physics
      model (quasistatic or weld contact).

      Overrides: key=value (see Config below); groups: group=option.'
    footer: "Examples:\n  leaper plan env=env2 planner.contact=weld seed=3\n  leaper\
      \ plan env=env3 planner.algorithm=kpiece planner.time_limit=120\n  leaper plan\
      \ -m env=env1,env2,env3 planner.contact=quasistatic,weld seed=0,1,2 hydra/launcher=parallel\n\
      \  leaper plan --config-dir ~/my_scenes env=mine planner.contact=weld   # your\
      \ scene: ~/my_scenes/env/mine.yaml\n\nRun folder: hydra.run.dir=<dir>; sweeps:\
      \ -m with hydra/launcher=parallel|local|slurm|ray_cluster (conf/hydra/launcher/).\n\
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
    - hydra.run.dir=outputs/e3weldexec_s0
    - hydra.mode=RUN
    task:
    - env=env3
    - seed=0
    - planner.contact=weld
    - planner.attempts=8
    - planner.select=executable
    - env.physics.threads=1
    - progress=false
  job:
    name: plan
    chdir: false
    override_dirname: env.physics.threads=1,env=env3,planner.attempts=8,planner.contact=weld,planner.select=executable,progress=false,seed=0
    id: ???
    num: ???
    config_name: plan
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
    output_dir: /work/runs-211c8f7/outputs/e3weldexec_s0
    choices:
      env: env3
      planner: kpiece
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
