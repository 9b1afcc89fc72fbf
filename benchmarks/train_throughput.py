"""Training throughput, side by side in one process: real training vs the same update in plain PyTorch
vs the machine's matmul rate.

- `matmul_gflops`: fp32 1024 x 1024 matmuls with the same torch thread count.
- `plain_torch_updates_per_s`: the DDPG+HER update written in plain PyTorch (same 3 x 256 networks,
  batch 256, clipped target, action L2, two Adams, one backward) on a fixed random batch.
- `torchrl_update_only_per_s`: our `Agent.update` (TorchRL `HERDDPGLoss`) on a fixed batch.
- `training`: a real `Trainer` run on Env 1 (scripted plan, alpha 0.5): env steps/s while collecting
  (TorchRL Collector over the MuJoCo env), updates/s while updating (HER sampling + update),
  seconds per 1000 episodes, and the projected wall time of a 5000-episode run with evaluation.

- `plain_torch_bf16_autocast_updates_per_s`: the same plain update under bf16 autocast (information
  for whoever weighs mixed precision: `leaper train` is fp32, and bf16's effect on learning is untested).
- `plain_torch_updates_only_5000_episodes_s` (per schedule): a 5000-episode run's gradient updates
  alone at the plain fp32 PyTorch rate, a floor on its wall time for this update on this machine.
- `schedules`: the same real training with other envs x updates-per-cycle schedules (default 4x40,
  baselines' two-worker ratio of 10 updates per episode; the shipped default is 2x40, 20 per episode).

  nice .venv/bin/python benchmarks/train_throughput.py --threads 2 --episodes 60
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import time
from pathlib import Path

import torch

RESULTS = Path(__file__).parent / "results"


def matmul_gflops(seconds: float = 2.0) -> float:
    a, b = torch.randn(1024, 1024), torch.randn(1024, 1024)
    for _ in range(3):
        a @ b
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        a @ b
        n += 1
    return 2 * 1024**3 * n / (time.perf_counter() - t0) / 1e9


def plain_torch_updates_per_s(seconds: float = 5.0, batch: int = 256, bf16: bool = False) -> float:
    from leaper.learning.ddpg import GoalActor, GoalCritic

    actor, critic = GoalActor(16, 2, 3), GoalCritic(16, 2, 3)
    t_actor, t_critic = copy.deepcopy(actor).requires_grad_(False), copy.deepcopy(critic).requires_grad_(False)
    oa, oc = torch.optim.Adam(actor.parameters(), 1e-3, fused=True), torch.optim.Adam(critic.parameters(), 1e-3, fused=True)
    o, g, a, o2 = torch.randn(batch, 16), torch.randn(batch, 2), torch.rand(batch, 3) * 2 - 1, torch.randn(batch, 16)
    r = -torch.randint(0, 2, (batch, 1)).float()
    gamma = 0.98
    cparams = list(critic.parameters())

    def update():
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            with torch.no_grad():
                y = (r + gamma * t_critic(o2, g, t_actor(o2, g))).clamp(-1 / (1 - gamma), 0)
            lc = (critic(o, g, a) - y).pow(2).mean()
            for p in cparams:
                p.requires_grad_(False)
            pi = actor(o, g)
            la = -critic(o, g, pi).mean() + pi.pow(2).mean()
            for p in cparams:
                p.requires_grad_(True)
        oa.zero_grad(set_to_none=True)
        oc.zero_grad(set_to_none=True)
        (lc + la).backward()
        oa.step()
        oc.step()

    return _rate(update, seconds)


def _rate(fn, seconds: float) -> float:
    for _ in range(10):
        fn()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        fn()
        n += 1
    return n / (time.perf_counter() - t0)


def real_training(episodes: int, threads: int, overrides: tuple[str, ...] = ()) -> dict:
    from leaper.cli.common import compose_typed
    from leaper.config import TrainCommand
    from leaper.envs.rearrangement import RearrangementEnv
    from leaper.learning.reset import ResetDistribution
    from leaper.learning.scripted import scripted_push_plan
    from leaper.learning.trainer import Trainer
    from leaper.scene import Scene

    cfg = compose_typed("train", TrainCommand, [f"train.episodes={episodes}", f"env.physics.threads={threads}", *overrides])
    scene = Scene.from_config(cfg.env)
    env = RearrangementEnv(scene, num_envs=cfg.train.num_envs, seed=0)
    eval_env = RearrangementEnv(scene, num_envs=cfg.train.eval_episodes, seed=1)
    resets = ResetDistribution.from_config(cfg.reset, start=env.sample_start, plan=scripted_push_plan(scene).states)
    trainer = Trainer(env, eval_env, resets, cfg.agent, cfg.train, seed=0)
    t0 = time.perf_counter()
    trainer.train(episodes)
    wall = time.perf_counter() - t0
    c = trainer.counters
    t_eval = time.perf_counter()
    trainer.evaluate(cfg.train.eval_episodes)
    eval_s = time.perf_counter() - t_eval
    batch = trainer.buffer.sample()
    update_only = _rate(lambda: trainer.agent.update(batch.clone()), 5.0)
    per_episode = (c["collect_s"] + c["update_s"]) / c["episodes"]
    evals = cfg.train.episodes // cfg.train.eval_every + 1
    return {
        "episodes": c["episodes"], "env_steps": c["env_steps"], "updates": c["updates"], "wall_s": round(wall, 2),
        "env_steps_per_s_collecting": c["env_steps"] / c["collect_s"],
        "updates_per_s_training": c["updates"] / c["update_s"],
        "torchrl_update_only_per_s": update_only,
        "fraction_updating": c["update_s"] / (c["collect_s"] + c["update_s"]),
        "eval_20_episodes_s": eval_s,
        "s_per_1000_episodes": 1000 * per_episode,
        "projected_5000_episode_run_s": 5000 * per_episode + evals * eval_s + 5 * eval_s,
        "config": {"num_envs": cfg.train.num_envs, "updates_per_cycle": cfg.train.updates_per_cycle,
                   "batch_size": cfg.agent.batch_size, "hidden": cfg.agent.hidden, "layers": cfg.agent.layers},
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=2, help="torch and MuJoCo threads")
    ap.add_argument("--episodes", type=int, default=60, help="training episodes of the real-training measurement")
    ap.add_argument("--out", type=Path, default=RESULTS / "train_throughput.json")
    ap.add_argument("--schedules", nargs="*", default=["4x40"],
                    help="also measure these envs x updates-per-cycle schedules in the same run (4x40: baselines' two workers)")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    load0 = os.getloadavg()
    result = {"benchmark": "train_throughput", "threads": args.threads, "cpus": os.cpu_count(), "load_at_start": load0,
              "matmul_gflops": matmul_gflops(), "plain_torch_updates_per_s": plain_torch_updates_per_s(),
              # information only (leaper trains in fp32): what bf16 autocast would give this update here
              "plain_torch_bf16_autocast_updates_per_s": plain_torch_updates_per_s(bf16=True)}
    result["training"] = real_training(args.episodes, args.threads)  # the shipped defaults (conf/train.yaml)
    result["schedules"] = {}
    for sched in args.schedules:  # side by side in this process, so their ratio is not the machine's noise
        envs, updates = sched.split("x")
        result["schedules"][sched] = real_training(args.episodes, args.threads,
                                                   (f"train.num_envs={envs}", f"train.updates_per_cycle={updates}"))
    result["ratio_training_vs_plain"] = result["training"]["updates_per_s_training"] / result["plain_torch_updates_per_s"]
    result["ratio_update_only_vs_plain"] = result["training"]["torchrl_update_only_per_s"] / result["plain_torch_updates_per_s"]
    # What the schedule's gradient updates alone cost in a 5000-episode run at the plain fp32 PyTorch
    # rate, before any simulation or evaluation: the 15-minute target (900 s) is out of reach below it.
    for r in [result["training"], *result["schedules"].values()]:
        per_episode = r["config"]["updates_per_cycle"] / r["config"]["num_envs"]
        r["plain_torch_updates_only_5000_episodes_s"] = 5000 * per_episode / result["plain_torch_updates_per_s"]
    result["load_at_end"] = os.getloadavg()
    result["targets"] = {"ratio_vs_plain_min": 0.6, "projected_5000_episode_run_s_max": 900}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
