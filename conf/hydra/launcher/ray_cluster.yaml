# An existing Ray cluster: `ray start --head` (or your cluster's head node), then
# `leaper train -m hydra/launcher=ray_cluster hydra.launcher.ray.init.address=<head>:6379 seed=0,1,...`
defaults:
  - ray
  - _self_
ray:
  init:
    address: auto          # connect to the running cluster (RAY_ADDRESS or the local head); never start one
    # hydra-ray-launcher 1.2.2 always sets object_store_memory (a CI workaround of its own), which Ray 2.x
    # refuses when connecting to an existing cluster; an explicit null keeps its setdefault from adding it.
    object_store_memory: null
  remote:
    num_cpus: 2            # CPUs reserved per job (the env steps on 2 threads)
