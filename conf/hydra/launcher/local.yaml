# Local test of the Slurm code path: the same submitit launcher, executing jobs as local processes.
defaults:
  - submitit_local
  - _self_
timeout_min: 60            # wall-clock limit per job
cpus_per_task: 1           # each job's share of this machine
