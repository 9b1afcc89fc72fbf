# Reset distribution of LeaPER (Algorithm 1): a plan state with probability alpha, else a draw from S.
alpha: 0.5                 # probability that an episode starts from a plan state (0 = vanilla HER)
plan: null                 # path to a plan.npz; null = plan with the planner config (cached by content hash)
uniform: 0.0               # probability of a uniform state U (CartPole study only)
optimal: 0.0               # probability of a state from the optimal visitation distribution O (CartPole study only)
