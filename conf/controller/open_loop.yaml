# The paper's "Open-Loop": the plan run in MuJoCo by a velocity controller that tracks the plan's
# hand states, u = u_plan + tracking_gain * (hand_plan - hand) / dt. Give plan=<plan.npz>.
name: open_loop            # controller kind
tracking_gain: 0.5         # 1 = dead-beat (reach the planned hand pose in one step); 0 = replay the plan's velocities
iterations: 30             # (iLQR only)
tol: 0.0001                # (iLQR only)
max_seconds: 60.0          # (iLQR only)
regularization: control    # (iLQR only)
fd_eps: 0.002              # (iLQR only)
coords: pose               # (iLQR only)
fd_timestep: 0.01          # (iLQR only)
linearization: step        # (iLQR only)
w_hand: 0.1                # (iLQR only)
w_target: 10.0             # (iLQR only)
w_cubes: 0.0               # (iLQR only)
w_yaw: 0.1                 # (iLQR only)
w_velocity: 0.01           # (iLQR only)
w_control: 1.0             # (iLQR only)
w_terminal: 1000.0         # (iLQR only)
replan_every: 0            # (iLQR only)
window: 15                 # (iLQR only)
window_iterations: 3       # (iLQR only)
terminal: goal             # (iLQR only)
