# reset=leaper on env=env2 (train.yaml applies reset/scene/<reset>_<env>.yaml when it exists): fewer plan resets.
# Measured at 5000 episodes, seeds 0-4 (docs/results.md, "Env 2, alpha"): alpha 0.2 ended at 0.89 [0.86, 0.92] from S
# and reached 80 % in every seed (median 2300 episodes) against alpha 0.5's 0.69 [0.33, 1.00] (4 of 5 seeds, 3000).
alpha: 0.2
