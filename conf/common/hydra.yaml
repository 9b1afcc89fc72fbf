# @package hydra
# Hydra settings shared by every command (each primary config adds its job name and --help text).
run:
  dir: outputs/${hydra.job.name}/${now:%Y-%m-%d}/${now:%H-%M-%S}   # the run folder; choose it with hydra.run.dir=<dir>
sweep:
  dir: outputs/multirun/${hydra.job.name}/${now:%Y-%m-%d}/${now:%H-%M-%S}   # one folder per sweep
  subdir: ${hydra.job.num}_${hydra.job.override_dirname}   # one folder per job, named by its overrides
job:
  chdir: false             # stay in the launch folder; artifacts go to the run folder explicitly
  config:
    override_dirname:      # job folder names leave out paths and run-folder settings
      exclude_keys: [reset.plan, checkpoint, plan, hydra.run.dir, hydra.sweep.dir, cache_dir, ablate.collect]
help:
  # Hydra's default template, its group list ($APP_CONFIG_GROUPS) replaced by one without the typed
  # schemas (base_*) and common/, which are not choices (cli/common.py: config_groups_help)
  template: |-
    ${hydra.help.header}
    == Configuration groups ==
    Compose your configuration from those groups (group=option; * marks this command line's choice)

    ${leaper_config_groups:}

    == Config ==
    Override anything in the config (foo.bar=value)

    $CONFIG

    ${hydra.help.footer}
