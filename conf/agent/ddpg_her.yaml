# DDPG + HER with the hyperparameters of OpenAI baselines' HER, which the paper follows.
hidden: 256                # units per hidden layer of actor and critic
layers: 3                  # hidden layers
lr_actor: 0.001            # Adam learning rate of the actor. The paper states 0.01; baselines' HER (whose defaults the
                           # paper says it kept) uses 0.001, and so do we: a minimal DDPG+HER calibration run learned Env 1 with it
lr_critic: 0.001           # Adam learning rate of the critic (same reasoning)
batch_size: 256            # transitions per gradient update
gamma: null                # discount; null = 1 - 1/T with T the horizon (baselines' HER)
polyak: 0.95               # target networks: theta' <- polyak * theta' + (1 - polyak) * theta, once per cycle
action_l2: 0.05            # weight of the actor's action-L2 penalty (on normalised actions). Baselines' 1.0 makes the
                           # policy creep when goals are ~1 m away: Env 2 learned only with 0.05, and Env 1 faster
                           # (docs/commands/train.md, "The action penalty"); 1.0 is behind the Env 1 sweep in docs/results.md
noise_std: 0.2             # Gaussian exploration noise on the normalised action
random_eps: 0.3            # probability of a uniformly random action
her_k: 4                   # HER replay goals per real goal: her_ratio = 1 - 1/(1 + k) = 0.8
norm_clip: 5.0             # normalised observations and goals are clipped to +- norm_clip
buffer_size: 1000000       # replay capacity in transitions
update: fused              # how the cycle's gradient steps run, same algorithm either way: fused = one HER sample per
                           # cycle and a hand-written backward without autograd (ddpg.FusedHERDDPGUpdate, tested to give
                           # HERDDPGLoss's parameters); torchrl = TorchRL's HERDDPGLoss + autograd per step (the reference)
compile: false             # fused only: torch.compile each step's gradient math (inductor); same numbers (tested), but only
                           # +7 % updates per CPU second here after a first compile of ~3 minutes (loaded 2-core machine)
