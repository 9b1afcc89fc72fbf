"""Learning: DDPG + HER on TorchRL with planned episodic resets (LeaPER, Algorithm 1).

- `reset.ResetDistribution`: the mixture of initial-state sources (start S, plan, uniform U, optimal O).
- `torchrl_env.GoalEnvTorchRL`: any batched `GoalEnv` as a TorchRL env with partial resets from it.
- `her`: TorchRL's HERReplayBuffer with the fixes it needs here; `ddpg`: networks and `HERDDPGLoss`.
- `agent.Agent`, `trainer.Trainer`: the learner and its loop (callbacks: on_eval, on_metrics, ...).
- `policy.load_policy(path) -> Policy`: the trained controller; `policy.export_onnx`.
- `train.train(cfg, run_dir)`: the `leaper train` job.
Submodules are imported on use: importing torch/torchrl is slow.
"""
