# reset=leaper on env=env2 (train.yaml applies reset/scene/<reset>_<env>.yaml when it exists): fewer plan resets.
# Chosen on seeds 0-4 at 5000 episodes (docs/results.md, "Env 2, alpha"): alpha 0.2 ended at 0.89 [0.86, 0.92] from S
# and reached 80 % in every seed (median 2300 episodes; HER 4100) against alpha 0.5's 0.69 [0.33, 1.00] (4 of 5 seeds,
# 3000); 0.1 and 0.8 were slower. On held-out seeds 5-9 (docs/results.md, "held-out seeds") the final success held
# (mean 0.90; HER 0.79) but the speed did not: 80 % first in 3 of 5 seeds, median 3000 episodes against HER's 3100.
alpha: 0.2
