# A learned policy from `leaper train` (give checkpoint=<run folder or checkpoint file>).
name: policy               # controller kind
iterations: 30             # (iLQR only)
tol: 0.0001                # (iLQR only)
fd_eps: 1.0e-06            # (iLQR only)
