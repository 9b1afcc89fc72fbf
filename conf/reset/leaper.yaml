# Reset distribution of LeaPER (Algorithm 1): a plan state with probability alpha, else a draw from S.
alpha: 0.5                 # probability that an episode starts from a plan state (0 = vanilla HER)
plan: null                 # path to a plan.npz; null = plan with the planner config (cached by content hash)
uniform: 0.0               # probability of a uniform state U (CartPole study only)
optimal: 0.0               # probability of a state from the optimal visitation distribution O (CartPole study only)
plan_sampling: uniform     # which plan state a planned reset uses: uniform (Algorithm 1) | frontier (a curriculum beyond the
                           # paper: plan states weighted by p(1-p), p their running success estimate; README "Frontier curriculum")
frontier_floor: 0.2        # frontier: share of the plan draws that stays uniform, so no plan state is ever starved
frontier_bandwidth: 3.0    # smoothing of the per-state success estimates over neighbouring plan states (Gaussian, in states)
frontier_memory: 500.0     # forgetting of those estimates: counts decay by 1 - 1/memory per episode from the plan
