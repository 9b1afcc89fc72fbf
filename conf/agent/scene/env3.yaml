# agent settings of env=env3 (train.yaml applies agent/scene/<env>.yaml when it exists, for every method; the command
# line still wins): 5-step returns for the critic, with the scene's velocities (conf/env/env3.yaml says what they gave).
n_step: 5
