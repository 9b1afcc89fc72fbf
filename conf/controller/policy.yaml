# A learned policy from `leaper train` (give checkpoint=<run folder or checkpoint file>).
name: policy               # controller kind
tracking_gain: 0.5         # (open_loop only)
iterations: 30             # (iLQR only)
tol: 0.0001                # (iLQR only)
fd_eps: 0.001              # (iLQR only)
linearization: step        # (iLQR only)
w_hand: 1.0                # (iLQR only)
w_target: 10.0             # (iLQR only)
w_cubes: 0.1               # (iLQR only)
w_velocity: 0.01           # (iLQR only)
w_control: 0.1             # (iLQR only)
w_terminal: 100.0          # (iLQR only)
