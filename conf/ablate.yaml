# leaper ablate: the CartPole study of reset distributions S, U and O (the paper's motivating example).
# Lambda^{A=a}_{B,C}: P(A) = a, P(B) = (1 - a) r, P(C) = (1 - a)(1 - r) with r = ablate.ratio(s).
# Every key's default and comment: leaper/config.py and leaper/*/config.py (`--cfg job` prints them all).
defaults:
  - ablate_schema           # the typed schema (leaper/config.py): every key, its type and default
  - common/hydra          # run and sweep folders shared by every command (conf/common/hydra.yaml)
  - env: cartpole          # the CartPole task (conf/env/cartpole.yaml); the only env this study runs
  - agent: ddpg_her        # the same DDPG+HER as leaper train; CartPole-sized overrides below
  - _self_
agent:                     # the study's changes to the AgentConfig defaults for a 5-d task (see the README's CartPole section)
  hidden: 64               # units per hidden layer (3 x 256 is for the 16-d rearrangement scenes)
  layers: 2                # hidden layers
  random_eps: 0.1          # random actions 10 % of the time (baselines: 30 %): a random 10 N push topples the pole
  noise_std: 0.1           # Gaussian exploration noise on the normalised force (baselines: 0.2), same reason
  polyak: 0.9              # target networks move 10 % after every (one-episode) round: with 0.95 per 8-episode round the
                           # critic's values stayed near -1..-3 where a failed state is worth ~-30, and no mixture learned
                           # (agent.action_l2 keeps the default 0.05: with baselines' 1.0 the learners stayed at the zero-force policy)
hydra:
  job:
    name: ablate
  help:
    header: |-
      leaper ablate: the CartPole study: reset mixtures of S, U and O, and KL curves.
      Overrides: key=value (see Config below); groups: group=option.
    footer: |-
      Examples:
        leaper ablate                                  # all three panels, default budget
        leaper ablate ablate.panels=[b] ablate.seeds=2

      Run folder: hydra.run.dir=<dir>; sweeps: -m with hydra/launcher=parallel|local|slurm|ray_cluster (conf/hydra/launcher/).
      Powered by Hydra (https://hydra.cc). Use --hydra-help to view Hydra specific help.
