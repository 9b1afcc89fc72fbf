# @package _global_
# QS LeaPER, the paper's method: planned resets (alpha 0.5) from a quasi-static PC-RRT plan.
defaults:
  - override /reset: leaper
planner:
  contact: quasistatic
