"""The paper's CartPole study (its "motivating example"), run by `leaper ablate`.

config (typed `ablate:` block) -> optimal (pi* from the shared iLQR, O) -> mixtures (Lambda -> reset
weights) -> training (the project's DDPG+HER per mixture) -> evaluation (KL to O, success from S,
estimators in kl) -> study (orchestration, ablation.csv, summary) -> plots (one figure per panel).
"""
