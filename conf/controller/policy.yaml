# A learned policy from `leaper train` (give checkpoint=<run folder or checkpoint file>).
# Every key, its default and comment: ControllerConfig in leaper/control/config.py.
defaults:
  - base_controller        # the typed controller config
  - _self_
name: policy
