# @package _global_
# The paper's baseline, vanilla HER: every episode starts from S (reset.alpha 0; no plan is made).
defaults:
  - override /reset: her
