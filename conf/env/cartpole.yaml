# CartPole of the paper's motivating example (leaper ablate only): move the cart from rest at
# x = 0 to x_G and arrive with the pole up. Analytic frictionless cart-pole dynamics
# (Barto et al. 1983 / Florian 2007, Gym's masses, a longer pole), RK4, batched in numpy.
# State (x, x_dot, theta, theta_dot): metres, m/s, radians from upright, rad/s.
name: cartpole             # env name; leaper train/eval/plan refuse it (they need a rearrangement scene)
cart_mass: 1.0             # kg
pole_mass: 0.1             # kg
pole_half_length: 1.0      # m, pivot to the pole's centre of mass (a 2 m pole: slower to fall than Gym's 1 m)
gravity: 9.81              # m/s^2
force_max: 10.0            # N; the action is a horizontal force on the cart in [-force_max, force_max]
control_dt: 0.1            # s per control step (10 Hz, as the rearrangement envs)
substeps: 4                # RK4 substeps per control step (25 ms each)
horizon: 30                # control steps per episode (3 s), fixed: no early termination
goal_x: 0.5                # x_G, m: the cart position to reach
goal_tolerance_x: 0.1      # m: |x - x_G| within this counts as at the goal
goal_tolerance_theta: 0.2  # rad: |theta| within this counts as pole up
start_noise: [0.05, 0.05, 0.05, 0.05]   # S: half-widths of uniform noise around x_I = (0, 0, 0, 0)
bounds_low: [-2.0, -2.0, -0.6, -2.0]    # U: lower state bounds (x, x_dot, theta, theta_dot); the cart may leave them
bounds_high: [2.0, 2.0, 0.6, 2.0]       # U: upper state bounds
