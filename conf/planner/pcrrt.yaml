# PC-RRT: kinodynamic planning in OMPL whose propagation pushes the objects in a 2-D pymunk model.
contact: quasistatic       # contact model: quasistatic (the paper's), weld (relaxed: target welded to the hand at first contact), dynamic
algorithm: rrt             # OMPL control planner: rrt (the paper's), kpiece (KPIECE1 on a target-xy + hand-xy grid), est, syclop_rrt, syclop_est
time_limit: 60.0           # seconds of search before giving up (exit code 3, no plan.npz); not part of the plan cache key
goal_bias: 0.05            # rrt only: probability of growing towards a sampled goal state (target in the goal disc)
goal_fraction: 0.5         # the plan must bring the target within goal_fraction * env.goal.radius of the goal: well inside
                           # the disc, so a policy or tracker that ends a little off the plan still succeeds (1.0: plans ended
                           # at the disc's edge, e.g. Env 1's 4.7 cm from the centre of a 5 cm disc)
shortcut: true             # replace the plan's transit detours (only the hand moves) by direct moves, checked by replay
                           # (leaper/planning/shortcut.py); false keeps the search's path as found
clearance: 0.02            # metres every cube keeps from every wall (0 = sliding along walls allowed, the earlier plans):
                           # a plan that slides the target along a wall relies on friction the 2-D model knows only nominally
min_control_steps: 1       # a sampled control is held for min..max control steps of env.control_dt
max_control_steps: 10
substeps: 10               # pymunk steps per control step (10 ms each at 10 Hz control)
target_weight: 10.0        # weight of the target's SE(2) subspace in the state distance: RRT then extends nodes whose target is near a sample (4: env3 QS 2/10 solved in 60 s; 10: 4/4)
cell_target: 0.04          # kpiece/syclop: grid cell size (m) of the projection on the target's x, y
cell_hand: 0.08            # kpiece: grid cell size (m) of the projection on the hand's x, y
syclop_grid: 10            # syclop_*: cells per side of the target-xy decomposition of the table
progress_period: 1.0       # seconds between progress lines (elapsed, tree size, best goal distance)
attempts: 1                # independent searches (seeds derived from seed); the plan with the fewest steps is kept (README "Planning")
