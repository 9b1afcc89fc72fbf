# PC-RRT: kinodynamic planning in OMPL whose propagation pushes the objects in a 2-D pymunk model.
contact: quasistatic       # contact model: quasistatic (the paper's), weld (relaxed: target welded to the hand at first contact), dynamic
algorithm: rrt             # OMPL control planner: rrt, kpiece (KPIECE1 with a projection), est, syclop_rrt, syclop_est
time_limit: 60.0           # seconds of planning before giving up (exit code 3, no plan.npz)
goal_bias: 0.05            # probability of sampling a goal state when growing the tree
min_control_steps: 1       # a sampled control is held for min..max control steps of env.control_dt
max_control_steps: 10
substeps: 10               # pymunk steps per control step
target_weight: 4.0         # weight of the target's SE(2) subspace in the state distance (helps RRT push the target)
