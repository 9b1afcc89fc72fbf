# @package _global_
# QS LeaPER, the paper's method: planned resets (alpha 0.5; 0.2 on Env 2, conf/reset/scene/) from a quasi-static PC-RRT plan.
defaults:
  - override /reset: leaper
planner:
  contact: quasistatic
