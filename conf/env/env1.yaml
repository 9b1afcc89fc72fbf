# Env 1 of the paper: push the target from the front of the table to a goal at the back,
# through two movable cubes; no wall. A scene file extends the base scene (leaper/envs/config.py:
# the table, hand, cubes, start noise, control and physics shared by every scene) and sets what is
# its own. World frame: x to the right, y away from the robot; metres, radians; poses [x, y, yaw].
defaults:
  - base_scene             # the typed base scene: every key, its type and default
  - _self_
name: env1                 # scene name, stored in plans, checkpoints and eval.json
cubes:
  others:                  # x_I of cube 2 and cube 3 (blue), near the path so pushes meet them
    - [0.39, 0.38, 0.3]
    - [0.61, 0.47, -0.2]
walls: []                  # immovable obstacles [centre_x, centre_y, size_x, size_y, yaw]; none here
goal:
  position: [0.5, 0.60]    # x_G of the target: a 40 cm push from its start at (0.5, 0.2)
