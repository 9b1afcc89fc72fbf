# iLQR around the planned trajectory, initialised with the plan's controls, applied with its
# time-varying feedback gains u_t = U_t + K_t (x_t - X_t), computed on the nominal MuJoCo model;
# with replan_every > 0 re-solved on a receding horizon from each episode's current state.
name: ilqr                 # controller kind
tracking_gain: 0.5         # (open_loop only)
iterations: 30             # maximum iLQR iterations (backward + forward passes)
tol: 0.0001                # converged when a full Newton step lowers the cost by less than tol (relative)
max_seconds: 60.0          # wall-clock limit of the plan solve (reason time_limit when hit)
regularization: control    # Levenberg-Marquardt mu on Q_uu (control) or on V_xx (state)
fd_eps: 0.002              # central-difference step (m, rad, control units) of the whole 0.1 s step
coords: pose               # pose: iLQR's state is the 4 bodies' (x, y, yaw) | full: also their rates
fd_timestep: 0.01          # MuJoCo timestep of the derivative model (s): coarser = smoother, cheaper; the true step keeps 2 ms
linearization: step        # step: central differences of the whole 0.1 s control | chain: mjd_transitionFD per 2 ms substep, chained
w_hand: 0.1                # cost of 1 cm of hand error to the plan (the quasistatic plan's hand path fails in MuJoCo: only a weak guide)
w_target: 10.0             # cost of 1 cm of target error to the plan
w_cubes: 0.0               # cost of 1 cm of error of the two other cubes (where they end up does not decide success)
w_yaw: 0.1                 # weight of 0.1 rad of any body's yaw error relative to 1 cm of its position error
w_velocity: 0.01           # cost of 0.1 m/s (rad/s) of any body's velocity
w_control: 1.0             # cost of a control at its limit away from the plan's control (keeps the gains moderate)
w_terminal: 1000.0         # extra cost of 1 cm of final target error to `terminal`
replan_every: 0            # receding horizon: re-solve every k steps from the episode's state (0 = off)
window: 15                 # steps of each receding-horizon solve
window_iterations: 3       # iLQR iterations per receding-horizon solve (warm-started)
terminal: goal             # goal: final target position against the goal centre | plan: against the plan's last state
