# Slurm through submitit: `leaper train -m hydra/launcher=slurm hydra.launcher.partition=<p> seed=0,1,2,...`
# Each job is one Slurm array task in its own sweep subfolder. On preemption or timeout submitit
# requeues the job (up to max_num_timeout times) into the same folder, and `leaper train` resumes
# from that folder's last checkpoint (train.auto_resume=true, the default).
defaults:
  - submitit_slurm
  - _self_
timeout_min: 180           # wall-clock limit per job (5000 Env 1 episodes were projected at 56 min on a loaded 2-core machine)
cpus_per_task: 2           # the env steps on 2 threads; torch uses the rest
mem_gb: 8                  # replay buffer (1e6 transitions) + MuJoCo worlds fit easily
partition: null            # your cluster's partition (required on most clusters)
max_num_timeout: 3         # requeue a preempted/timed-out job up to this many times
signal_delay_s: 120        # USR1 this long before the limit, so the job can checkpoint and requeue
array_parallelism: 64      # at most this many jobs of a sweep run at once
