# @package _global_
# Weld LeaPER, the paper's second claim: planned resets (alpha 0.5) from a weld-contact PC-RRT plan.
defaults:
  - override /reset: leaper
planner:
  contact: weld
