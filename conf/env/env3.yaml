# Env 3 of the paper: a 70 x 8 cm wall spans most of the table; the only way round is an 18 cm
# gap on the right, so the target travels right, forward through the gap, then left to the goal.
# Episodes are 150 steps. Extends the base scene (leaper/envs/config.py). World frame: x to the
# right, y away from the robot; metres, radians.
defaults:
  - base_scene             # the typed base scene: every key, its type and default
  # Round this wall RRT (the paper's planner) needs 11-36 CPU-s for a quasi-static plan and missed OMPL's 60 s wall-clock
  # limit in 1 of 10 seeds at load 3 (more when loaded); KPIECE1 solved 10 of 10, median 8 CPU-s (docs/benchmarks.md).
  # A scene file can choose its planner like this; `planner=pcrrt` on the command line still wins.
  - override /planner@_global_.planner: kpiece
  - _self_
name: env3                 # scene name, stored in plans, checkpoints and eval.json
cubes:
  others:                  # x_I of cube 2 and cube 3 (blue), near the path so pushes meet them
    - [0.30, 0.28, 0.3]
    - [0.74, 0.60, -0.2]
walls:                     # immovable obstacles [centre_x, centre_y, size_x, size_y, yaw]
  - [0.47, 0.42, 0.70, 0.08, 0.0]  # the 70 x 8 cm wall from x=0.12 to 0.82: an 18 cm gap to the right edge
goal:
  position: [0.5, 0.64]    # x_G of the target, behind the wall
horizon: 150               # control steps per episode (the base scene's 50 are too few for the detour)
# Beyond the paper (its observation is the 16-d poses): Env 3 observes every body's velocity as well (28-d), and its
# critic learns from 5-step returns (conf/agent/scene/env3.yaml), for every method. With both, 5000 episodes, seeds 0-2
# (docs/results.md, "Env 3 with velocities"): HER 0.94 / 0.94 / 0.56 from S, QS LeaPER on its own plans 0.83 / 0.47 /
# 0.14, Weld LeaPER 0.00 / 0.65 / 0.01; with neither (the paper's settings) 0.00 / 0.00 / 0.00, 0.50 / 0.00 / 0.00 and
# 0.00 / 0.00 / 0.00. `env.obs_velocities=false agent.n_step=1` is the paper's learner (and evaluates its policies).
obs_velocities: true
