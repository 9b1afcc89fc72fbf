# Vanilla HER: every episode starts from the task's start distribution S.
defaults:
  - base_reset             # the typed reset config (leaper/learning/config.py)
  - _self_
alpha: 0.0                 # no planned resets
