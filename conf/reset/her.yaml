# Vanilla HER: every episode starts from the task's start distribution S.
alpha: 0.0                 # no planned resets
plan: null                 # unused with alpha 0
uniform: 0.0               # CartPole study only
optimal: 0.0               # CartPole study only
