# Hydra configs, importable as the module leaper.conf (config_path="pkg://leaper.conf").
# Importing it registers the typed schemas that the YAML files' defaults lists name (leaper/config.py),
# so an app that adds pkg://leaper.conf to its search path composes leaper's configs too.
from leaper.config import register_schemas

register_schemas()
