"""The command layer (installed as leaper.cli): compose Hydra config -> typed config -> one library call."""
