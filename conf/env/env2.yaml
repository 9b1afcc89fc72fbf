# Env 2 of the paper: as Env 1, but a 30 x 8 cm immovable wall stands between the target and
# the goal, so the target must be pushed around it, past the movable cubes. World frame: x to the right, y away from the robot,
# metres and radians. Poses are [x, y, yaw]. A new scene is a new file like this one.
name: env2                 # scene name, stored in plans, checkpoints and eval.json
table:                     # table top (also the planner's state-space bounds); bodies' centres stay inside
  x_min: 0.0
  x_max: 1.0
  y_min: 0.0
  y_max: 0.8
  friction: 0.5            # nominal sliding friction of the table surface
hand:                      # BarrettHand-like footprint on an SE(2) base (slide x, slide y, hinge yaw)
  start: [0.5, 0.08, 0.0]  # x_I of the hand; at yaw 0 the fingers point to +y
  boxes:                   # footprint boxes in the hand frame: [centre_x, centre_y, size_x, size_y]
    - [0.0, 0.0, 0.13, 0.03]        # palm, 13 x 3 cm
    - [-0.055, 0.0325, 0.02, 0.035] # left finger: with the right one a 9 cm wide, 3.5 cm deep cradle
    - [0.055, 0.0325, 0.02, 0.035]  # right finger
  mass: 1.0                # kg (velocity-servoed, so mass matters little)
  friction: 0.5            # nominal friction of the hand's surfaces
cubes:                     # the target and two movable cubes
  size: 0.08               # side length, 8 cm as in the paper
  mass: 0.3                # nominal mass, kg
  friction: 0.5            # nominal friction
  target: [0.5, 0.20, 0.0] # x_I of the target (the green cube)
  others:                  # x_I of cube 2 and cube 3 (blue), near the path so pushes meet them
    - [0.28, 0.30, 0.3]
    - [0.76, 0.58, -0.2]
walls:                     # immovable obstacles [centre_x, centre_y, size_x, size_y, yaw]
  - [0.5, 0.42, 0.30, 0.08, 0.0]   # the 30 x 8 cm wall across the direct path
start_noise:               # the test-time start distribution S: x_I plus uniform noise on every body
  position: 0.02           # +- metres on x and y
  yaw: 0.2                 # +- radians
goal:
  position: [0.5, 0.62]    # x_G of the target, just behind the wall
  radius: 0.05             # goal disc radius (success and reward 0 inside)
horizon: 50                # control steps per episode (50 in Env 1 and 2, 150 in Env 3)
control_dt: 0.1            # seconds per control step: the policy acts at 10 Hz
action_limits: [0.25, 0.25, 2.5]  # |vx| m/s, |vy| m/s, |wz| rad/s of the hand (the paper's limits)
physics:                   # MuJoCo model settings
  timestep: 0.002          # simulation step; control_dt / timestep = 50 substeps per control
  kv: [200.0, 200.0, 2.0]  # velocity-actuator gains of the hand's x, y, yaw joints
  force_factor: 6.0        # actuator force range = force_factor * kv * action limit (clamping makes yaw oscillate)
  hand_armature: 0.01      # joint armature of the hand: keeps the yaw servo stable
  hand_height: 0.06        # height of the hand's boxes, which float 2 mm above the table
  threads: 2               # worker threads that step a batch of environments in parallel
randomisation:             # per-episode domain randomisation (the paper's appendix), seeded
  enabled: true            # false = nominal physics in every episode
  mass_std: 2.0            # mass of movable bodies ~ Normal(nominal, mass_std * nominal)
  friction_std: 2.0        # friction of all bodies ~ Normal(nominal, friction_std * nominal)
  min_fraction: 0.05       # a draw below min_fraction * nominal is invalid and redrawn
obs_noise:                 # optional observation noise (the paper's real-robot training)
  enabled: false
  position: 0.01           # uniform +- metres on every body's x, y
  yaw: 0.1                 # uniform +- radians on every body's yaw
