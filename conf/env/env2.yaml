# Env 2 of the paper: as Env 1, but a 30 x 8 cm immovable wall stands between the target and the
# goal, so the target must be pushed around it, past the movable cubes. Extends the base scene
# (leaper/envs/config.py). World frame: x to the right, y away from the robot; metres, radians.
defaults:
  - base_scene             # the typed base scene: every key, its type and default
  - _self_
name: env2                 # scene name, stored in plans, checkpoints and eval.json
cubes:
  others:                  # x_I of cube 2 and cube 3 (blue), near the path so pushes meet them
    - [0.28, 0.30, 0.3]
    - [0.76, 0.58, -0.2]
walls:                     # immovable obstacles [centre_x, centre_y, size_x, size_y, yaw]
  - [0.5, 0.42, 0.30, 0.08, 0.0]   # the 30 x 8 cm wall across the direct path
goal:
  position: [0.5, 0.62]    # x_G of the target, just behind the wall
