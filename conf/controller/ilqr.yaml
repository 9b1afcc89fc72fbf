# iLQR around the planned trajectory, initialised with the plan's controls, applied with its
# time-varying feedback gains u_t = U_t + K_t (x_t - X_t). Computed once on the nominal MuJoCo model.
name: ilqr                 # controller kind
tracking_gain: 0.5         # (open_loop only)
iterations: 30             # maximum iLQR iterations (backward + forward passes)
tol: 0.0001                # converged when a full Newton step lowers the cost by less than tol (relative)
fd_eps: 0.001              # finite-difference step (m, rad, m/s, control units): a mm-scale secant of the contact dynamics
linearization: step        # step: central differences of the whole 0.1 s control | chain: mjd_transitionFD per 2 ms substep, chained
w_hand: 1.0                # cost of 1 cm / 0.1 rad of hand error to the plan
w_target: 10.0             # cost of 1 cm / 0.1 rad of target error to the plan
w_cubes: 0.1               # cost of 1 cm / 0.1 rad of error of the two other cubes
w_velocity: 0.01           # cost of 0.1 m/s (rad/s) of any body's velocity
w_control: 0.1             # cost of a control at its limit away from the plan's control
w_terminal: 100.0          # extra cost of 1 cm of final target error (the plan ends at the goal)
