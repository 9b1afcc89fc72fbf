# @package _global_
# Weld LeaPER, the paper's second claim: planned resets (alpha 0.5; 0.2 on Env 2, conf/reset/scene/) from a weld-contact PC-RRT plan.
defaults:
  - override /reset: leaper
planner:
  contact: weld
