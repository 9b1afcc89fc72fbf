# leaper ablate: the CartPole study of reset distributions S, U and O (the paper's motivating example).
# Lambda^{A=a}_{B,C}: P(A) = a, P(B) = (1 - a) r, P(C) = (1 - a)(1 - r) with r = ablate.ratio(s).
defaults:
  - env: cartpole          # the CartPole task (conf/env/cartpole.yaml); the only env this study runs
  - agent: ddpg_her        # the same DDPG+HER as leaper train; CartPole-sized overrides below
  - _self_
agent:                     # overrides of conf/agent/ddpg_her.yaml for a 5-d task (see the README's CartPole section)
  hidden: 64               # units per hidden layer (3 x 256 is for the 16-d rearrangement scenes)
  layers: 2                # hidden layers
  random_eps: 0.1          # random actions 10 % of the time (baselines: 30 %): a random 10 N push topples the pole
  noise_std: 0.1           # Gaussian exploration noise on the normalised force (baselines: 0.2), same reason
  action_l2: 1.0           # baselines' value, with which the study was measured (the scenes' default is 0.05)
ablate:
  panels: [b, c, d]        # b: Lambda^{O=0}_{U,S}, c: Lambda^{U=0}_{O,S}, d: Lambda^{S=0.5}_{O,U}
  ratios: [0.0, 0.25, 0.5, 1.0]  # r swept in each panel: the share of B (U in b, O in c and d)
  seeds: 3                 # training seeds per setting: seed, seed+1, ..., seed+seeds-1
  panel: null              # with ratio: train this one setting only (a Hydra multirun job); null = the grid
  ratio: null              # with panel: the one ratio r to train; null = all of ablate.ratios
  episodes: 300            # training episodes per setting and seed
  num_envs: 8              # CartPoles stepped as a batch during training (episodes per collection round)
  updates_per_cycle: 160   # gradient updates after each collection round: 20 per episode, as baselines' 40 per 2
  eval_every: 25           # KL and success rate are measured every this many training episodes (and at 0)
  eval_episodes: 200       # rollouts of the deterministic policy from S per measurement (success rate; one KL sample each)
  kl_estimator: histogram  # KL(rho_pi || O) estimator: histogram (binned, smoothed) | knn (Wang, Kulkarni & Verdu 2009)
  kl_bins: 8               # histogram: bins per state axis over the state bounds (+1 overflow bin at each end)
  kl_smoothing: 0.01       # histogram: pseudo-count added to every bin of O (keeps the KL finite)
  kl_k: 1                  # knn: k of the k-nearest-neighbour estimator
  kl_reference: 2000       # knn: i.i.d. states of O that every estimate compares against
  workers: 2               # trainings run in parallel processes (one torch thread each)
  collect: null            # a multirun folder: merge its jobs' ablation.csv into figures, train nothing
  optimal:                 # pi* = iLQR from x_I to (x_G, 0, 0, 0); O = states of its rollouts from S
    q_running: [1.0, 0.1, 1.0, 0.1]           # per-step cost weights on (x - x_G, x_dot, theta, theta_dot)
    q_final: [1000.0, 100.0, 1000.0, 100.0]   # final-state weights: at x_G, at rest, pole up
    r: 0.001               # cost weight on force^2 (N^-2)
    iterations: 100        # maximum iLQR iterations
    tol: 1.0e-06           # iLQR stops when the relative cost decrease falls below this
    rollouts: 500          # pi* rollouts from S whose states form O
    seed: 0                # seed of those S draws and of the KL reference sample (fixed across training seeds)
seed: 0                    # first training seed (torch, numpy, envs)
hydra:
  help:
    header: |-
      leaper ablate: the CartPole study: reset mixtures of S, U and O, and KL curves.
      Overrides: key=value (see Config below); groups: group=option.
    footer: |-
      Examples:
        leaper ablate                                  # all three panels, default budget
        leaper ablate ablate.panels=[b] ablate.seeds=2

      Run folder: hydra.run.dir=<dir>; sweeps: -m with hydra/launcher=joblib|submitit_local|slurm|ray.
      Powered by Hydra (https://hydra.cc). Use --hydra-help to view Hydra specific help.
  run:
    dir: outputs/ablate/${now:%Y-%m-%d}/${now:%H-%M-%S}   # the run folder; choose it with hydra.run.dir=<dir>
  sweep:
    dir: outputs/multirun/ablate/${now:%Y-%m-%d}/${now:%H-%M-%S}   # one folder per sweep
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}   # one folder per job, named by its overrides
  job:
    name: ablate              # job name in Hydra's logs
    chdir: false           # stay in the launch folder; artifacts go to the run folder explicitly
    config:
      override_dirname:
        exclude_keys: [reset.plan, checkpoint, plan, hydra.run.dir, hydra.sweep.dir, cache_dir, ablate.collect]
