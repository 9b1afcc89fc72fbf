# Hydra configs, importable as the module leaper.conf (config_path="pkg://leaper.conf").
