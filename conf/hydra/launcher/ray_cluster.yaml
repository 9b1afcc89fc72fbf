# An existing Ray cluster: `ray start --head` (or your cluster's head node), then
# `leaper train -m hydra/launcher=ray_cluster hydra.launcher.ray.init.address=<head>:6379 seed=0,1,...`
defaults:
  - ray
  - _self_
ray:
  init:
    address: auto          # connect to the running cluster (RAY_ADDRESS or the local head); never start one
  remote:
    num_cpus: 2            # CPUs reserved per job (the env steps on 2 threads)
