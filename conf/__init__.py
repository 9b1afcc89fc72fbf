# Hydra configs, importable as the module leaper.conf (config_path="pkg://leaper.conf").
# Importing leaper.config registers the typed schemas that the YAML files' defaults lists name, so an
# app that adds pkg://leaper.conf to its search path composes leaper's configs too.
import leaper.config  # noqa: F401
