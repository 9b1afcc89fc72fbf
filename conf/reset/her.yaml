# Vanilla HER: every episode starts from the task's start distribution S.
alpha: 0.0                 # no planned resets
plan: null                 # unused with alpha 0
uniform: 0.0               # CartPole study only
optimal: 0.0               # CartPole study only
plan_sampling: uniform     # which plan state a planned reset uses: uniform (Algorithm 1) | frontier (a curriculum beyond the
                           # paper: plan states weighted by p(1-p), p their running success estimate; README "Frontier curriculum")
frontier_floor: 0.2        # frontier: share of the plan draws that stays uniform, so no plan state is ever starved
frontier_bandwidth: 3.0    # smoothing of the per-state success estimates over neighbouring plan states (Gaussian, in states)
frontier_memory: 500.0     # forgetting of those estimates: counts decay by 1 - 1/memory per episode from the plan
