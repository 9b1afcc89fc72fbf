# Reset distribution of LeaPER (Algorithm 1): a plan state with probability alpha, else a draw from S.
# Every key, its default and comment: ResetConfig in leaper/learning/config.py.
defaults:
  - base_reset             # the typed reset config
  - _self_
alpha: 0.5                 # probability that an episode starts from a plan state
