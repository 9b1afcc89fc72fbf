# CartPole of the paper's motivating example (leaper ablate only): move the cart from rest at
# x = 0 to x_G. Every key, its default and comment: CartPoleConfig in leaper/envs/cartpole.py.
defaults:
  - base_cartpole          # the typed CartPole task
  - _self_
name: cartpole             # env name; leaper train/eval/plan refuse it (they need a rearrangement scene)
