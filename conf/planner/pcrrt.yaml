# PC-RRT: kinodynamic planning in OMPL whose propagation pushes the objects in a 2-D pymunk model.
# Every key, its default and comment: PlannerConfig in leaper/planning/config.py.
defaults:
  - base_planner           # the typed planner config
  - _self_
algorithm: rrt             # the paper's planner
