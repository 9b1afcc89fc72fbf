# PC-RRT's problem searched by KPIECE1 instead of RRT: same model and goal, grid-guided expansion.
# The fastest configuration measured here for the walled scenes (benchmarks/planning_time.py).
defaults:
  - base_planner           # the typed planner config (leaper/planning/config.py)
  - _self_
algorithm: kpiece          # KPIECE1 with a projection on (target x, target y, hand x, hand y)
# Env 3's quasi-static plan (conf/env/env3.yaml chooses this planner) took 25-90 s here beside other jobs; a search
# stops as soon as it solves, so the longer limit changes no plan, only how long an unsolvable problem is tried.
time_limit: 300.0
