# The plan run open-loop in MuJoCo: a velocity controller tracks the plan's hand states (give plan=<plan.npz>).
name: open_loop            # controller kind
iterations: 30             # (iLQR only)
tol: 0.0001                # (iLQR only)
fd_eps: 1.0e-06            # (iLQR only)
