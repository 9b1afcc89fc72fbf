# iLQR around the planned trajectory, initialised with the plan's controls, applied with its feedback gains.
name: ilqr                 # controller kind
iterations: 30             # maximum iLQR iterations
tol: 0.0001                # stop when the relative cost decrease falls below tol
fd_eps: 1.0e-06            # finite-difference step of MuJoCo's mjd_transitionFD linearisation
