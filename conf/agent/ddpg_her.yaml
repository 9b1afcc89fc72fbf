# DDPG + HER with the hyperparameters of OpenAI baselines' HER, which the paper follows.
# Every key, its default and the reason for it: AgentConfig in leaper/learning/config.py.
defaults:
  - base_agent             # the typed learner config
  - _self_
