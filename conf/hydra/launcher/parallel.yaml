# Local parallelism with joblib: `leaper train -m hydra/launcher=parallel seed=0,1 reset.alpha=0,0.5`
defaults:
  - joblib
  - _self_
n_jobs: 2                  # jobs at once; on a 2-core machine each job then gets one core
