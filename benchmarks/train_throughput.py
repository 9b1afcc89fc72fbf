"""Training throughput: the DDPG+HER update `leaper train` uses vs today's TorchRL eager path vs plain
PyTorch, measured interleaved in one process; with the full run, also real training on Env 1.

`--quick` (under ~3 minutes) prints one JSON object; the update rates are per gradient step of
3 x 256 networks at batch 256 (Env 1's sizes: 16-d observation, 2-d goal, 3-d action), in rounds
of one 40-update cycle per variant, the order rotating each round, so that every variant sees the
same machine load; ratios are of the totals, and per round (median) beside them. `cpu_time_*` are
the same per CPU second of this process: on a machine loaded by other jobs they estimate the ratios
the machine to itself would give better than wall time does (the load is recorded beside them).
- `leaper_updates_per_s`: `Agent.update_cycle` with agent.update=fused (the default): one HER sample
  of 40 x 256 from a filled buffer, then `FusedHERDDPGUpdate` (leaper/learning/ddpg.py);
- `torchrl_eager_updates_per_s`: `Agent.update_cycle` with agent.update=torchrl, the path of
  `leaper train` before the fused one: 40 x (HER sample of 256, HERDDPGLoss, autograd, two Adams);
- `plain_eager_updates_per_s`: the same update in plain PyTorch eager (autograd) on a fixed batch;
- `variants`: the techniques one at a time (`techniques` gives each one's factor):
  `torchrl_presampled` (HERDDPGLoss on fixed batches: the TorchRL/TensorDict cost beside plain),
  `fused_per_batch_adam_step` (hand-written backward with the stacked critic, one batch per call,
  targets per batch, `Adam.step()`), `fused_per_batch` (+ direct `_fused_adam_` calls),
  `fused_cycle_presampled` (+ the cycle's targets in one pass), `leaper` (+ one HER sample per cycle);
  `her_sample_40x256` and `her_sample_1x10240` time the sampling alone; with `--compile` also
  `leaper_compiled` (agent.compile=true; its first compile is timed apart, `first_compiled_cycle_s`).
Without `--quick`, real training runs too (`training`, `schedules`: a `Trainer` on Env 1 with a
scripted plan, for agent.update=fused and =torchrl), as before.
`devices`: cpu, and cuda when one is present (both reported under `by_device`). The plain eager
update runs on a fixed batch (no sampling); the other two include their HER sampling.

  OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python benchmarks/train_throughput.py --quick
  nice .venv/bin/python benchmarks/train_throughput.py --threads 2 --episodes 60
"""

from __future__ import annotations

import argparse
import copy
import json
import logging
import os
import platform
import statistics
import time
import warnings
from pathlib import Path

import torch
import torchrl  # noqa: F401  (imported first: it sets up its logger, which the next line quiets)

logging.getLogger("torchrl").setLevel(logging.WARNING)  # its INFO lines would go to stdout before the JSON

RESULTS = Path(__file__).parent / "results"


def matmul_gflops(seconds: float = 2.0, size: int = 1024, dtype=torch.float32, warmup: int = 3) -> float:
    """GFLOP/s of a square size x size matmul in `dtype` (1024: the machine's GEMM peak)."""
    a, b = torch.randn(size, size, dtype=dtype), torch.randn(size, size, dtype=dtype)
    for _ in range(warmup):
        a @ b
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        a @ b
        n += 1
    return 2 * size**3 * n / (time.perf_counter() - t0) / 1e9


def plain_update_fn(batch: int = 256, bf16: bool = False, device: str = "cpu"):
    """One DDPG+HER update in plain PyTorch eager (same networks and loss as HERDDPGLoss) on a fixed batch."""
    from leaper.learning.ddpg import GoalActor, GoalCritic

    actor, critic = GoalActor(16, 2, 3).to(device), GoalCritic(16, 2, 3).to(device)
    t_actor, t_critic = copy.deepcopy(actor).requires_grad_(False), copy.deepcopy(critic).requires_grad_(False)
    oa, oc = torch.optim.Adam(actor.parameters(), 1e-3, fused=True), torch.optim.Adam(critic.parameters(), 1e-3, fused=True)
    kw = {"device": device}
    o, g, a, o2 = torch.randn(batch, 16, **kw), torch.randn(batch, 2, **kw), torch.rand(batch, 3, **kw) * 2 - 1, torch.randn(batch, 16, **kw)
    r = -torch.randint(0, 2, (batch, 1), **kw).float()
    gamma = 0.98
    cparams = list(critic.parameters())

    def update():
        with torch.autocast(torch.device(device).type, dtype=torch.bfloat16, enabled=bf16):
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

    return update


def plain_torch_updates_per_s(seconds: float = 5.0, batch: int = 256, bf16: bool = False) -> float:
    return _rate(plain_update_fn(batch, bf16), seconds)


def _rate(fn, seconds: float) -> float:
    for _ in range(10):
        fn()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        fn()
        n += 1
    return n / (time.perf_counter() - t0)


def random_episodes(episodes: int, horizon: int = 50, seed: int = 0):
    """Random-walk transitions shaped like Env 1's (16-d observation, 2-d goals, 3-d action), episode ends done."""
    from tensordict import TensorDict

    g = torch.Generator().manual_seed(seed)
    ag = torch.randn(episodes, horizon + 1, 2, generator=g).cumsum(1) * 0.02
    obs = torch.randn(episodes, horizon + 1, 16, generator=g)
    goal = (torch.rand(episodes, 1, 2, generator=g) - 0.5).expand(episodes, horizon, 2)
    done = torch.zeros(episodes, horizon, 1, dtype=torch.bool)
    done[:, -1] = True
    return TensorDict({
        "observation": obs[:, :-1], "achieved_goal": ag[:, :-1], "desired_goal": goal,
        "action": torch.rand(episodes, horizon, 3, generator=g) * 2 - 1,
        "next": {"observation": obs[:, 1:], "achieved_goal": ag[:, 1:], "desired_goal": goal,
                 "reward": -torch.ones(episodes, horizon, 1), "done": done, "terminated": torch.zeros_like(done)},
    }, batch_size=[episodes, horizon]).reshape(-1)


def update_rates(budget_s: float, device: str = "cpu", n: int = 40, min_rounds: int = 2, compile: bool = False) -> dict:
    """Updates/s of each variant (module doc), measured in interleaved rounds of one n-update cycle each."""
    from leaper.envs.base import sparse_reward
    from leaper.learning.agent import Agent
    from leaper.learning.config import AgentConfig
    from leaper.learning.her import make_her_buffer

    torch.manual_seed(0)
    data = random_episodes(400)  # 20k transitions
    buffer = make_her_buffer(lambda ag, g: sparse_reward(ag, g, 0.05), 100_000, 256, k=4)
    buffer.extend(data)
    agents = {}
    for update in ("fused", "torchrl"):
        agents[update] = Agent(AgentConfig(update=update).validate(), 16, 2, 3, horizon=50, device=device)
        agents[update].update_normalisers(data)
    fused, eager = agents["fused"], agents["torchrl"]
    compile_s = None
    if compile:  # agent.compile=true: its first cycle compiles (minutes here; inductor caches it on disk)
        agents["compiled"] = Agent(AgentConfig(compile=True).validate(), 16, 2, 3, horizon=50, device=device)
        agents["compiled"].update_normalisers(data)
        t = time.perf_counter()
        agents["compiled"].update_cycle(buffer, n)
        compile_s = time.perf_counter() - t
    batches = [buffer.sample() for _ in range(n)]
    stacked = torch.cat(batches)
    plain = plain_update_fn(device=device)
    sync = torch.cuda.synchronize if torch.device(device).type == "cuda" else (lambda: None)

    def per_batch(direct_adam: bool):
        def run():
            fused.fused.direct_adam = direct_adam
            for b in batches:
                fused.update_fused(b, 1)
            fused.fused.direct_adam = True
        return run

    def sample_one():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            buffer.sample(n * 256)

    variants = {
        "leaper": lambda: fused.update_cycle(buffer, n),
        "torchrl_eager": lambda: eager.update_cycle(buffer, n),
        "plain_eager": lambda: [plain() for _ in range(n)],
        "torchrl_presampled": lambda: [eager.update(b.to(device)) for b in batches],
        "fused_per_batch_adam_step": per_batch(False),
        "fused_per_batch": per_batch(True),
        "fused_cycle_presampled": lambda: fused.update_fused(stacked, n),
        "her_sample_40x256": lambda: [buffer.sample() for _ in range(n)],
        "her_sample_1x10240": sample_one,
    }
    if compile:
        variants["leaper_compiled"] = lambda: agents["compiled"].update_cycle(buffer, n)
    names = list(variants)
    for f in variants.values():  # warm-up (first Adam steps, allocator)
        f()
    sync()
    times = {k: [] for k in names}
    cpu = {k: [] for k in names}  # this process's CPU seconds: less sensitive to other jobs than wall time
    t0, r = time.perf_counter(), 0
    while r < min_rounds or time.perf_counter() - t0 < budget_s:
        order = names[r % len(names):] + names[:r % len(names)]
        for k in order:
            t, c = time.perf_counter(), time.process_time()
            variants[k]()
            sync()
            times[k].append(time.perf_counter() - t)
            cpu[k].append(time.process_time() - c)
        r += 1
    rate = {k: n * len(v) / sum(v) for k, v in times.items()}
    cpu_rate = {k: n * len(v) / sum(v) for k, v in cpu.items()}

    def ratio(a: str, b: str) -> dict:
        per_round = [tb / ta for ta, tb in zip(times[a], times[b])]
        return {"of_totals": rate[a] / rate[b], "median_per_round": statistics.median(per_round),
                "min_per_round": min(per_round), "max_per_round": max(per_round)}

    def mean(v):
        return sum(v) / len(v)

    def techniques(r: dict, t: dict) -> dict:
        """Each technique's factor on updates/s over the step before it (module doc), from rates r."""
        return {
            "torchrl_loss_and_tensordict_vs_plain": r["torchrl_presampled"] / r["plain_eager"],
            "hand_written_backward_stacked_critic_vs_plain": r["fused_per_batch_adam_step"] / r["plain_eager"],
            "direct_fused_adam_kernel": r["fused_per_batch"] / r["fused_per_batch_adam_step"],
            "cycle_targets_in_one_pass_and_one_call_per_cycle": r["fused_cycle_presampled"] / r["fused_per_batch"],
            "one_her_sample_per_cycle_vs_40": (n / r["fused_cycle_presampled"] + mean(t["her_sample_40x256"])) / (n / r["leaper"]),
        }

    result = {
        "rounds": r, "updates_per_cycle": n, "seconds": round(time.perf_counter() - t0, 1),
        "first_compiled_cycle_s": compile_s,
        "leaper_updates_per_s": rate["leaper"], "torchrl_eager_updates_per_s": rate["torchrl_eager"],
        "plain_eager_updates_per_s": rate["plain_eager"],
        "leaper_vs_torchrl_eager": ratio("leaper", "torchrl_eager"), "leaper_vs_plain_eager": ratio("leaper", "plain_eager"),
        "variants_updates_per_s": {k: v for k, v in rate.items() if not k.startswith("her_sample")},
        # per CPU second of this process (all its threads): the ratios with the machine's other jobs factored out
        "cpu_time_updates_per_s": {k: v for k, v in cpu_rate.items() if not k.startswith("her_sample")},
        "cpu_time_leaper_vs_torchrl_eager": cpu_rate["leaper"] / cpu_rate["torchrl_eager"],
        "cpu_time_leaper_vs_plain_eager": cpu_rate["leaper"] / cpu_rate["plain_eager"],
        "her_sample_s_per_cycle": {"40x256": mean(times["her_sample_40x256"]), "1x10240": mean(times["her_sample_1x10240"])},
        "her_sample_cpu_s_per_cycle": {"40x256": mean(cpu["her_sample_40x256"]), "1x10240": mean(cpu["her_sample_1x10240"])},
        # from CPU-time rates (robust to other jobs), and from wall-clock rates
        "techniques": techniques(cpu_rate, cpu),
        "techniques_wall": techniques(rate, times),
    }
    if compile:
        result["techniques"]["torch_compile_of_each_step_vs_leaper"] = cpu_rate["leaper_compiled"] / cpu_rate["leaper"]
        result["techniques_wall"]["torch_compile_of_each_step_vs_leaper"] = rate["leaper_compiled"] / rate["leaper"]
    return result


def matmul_256_gflops(dtype=torch.float32, seconds: float = 1.0) -> float:
    """The update's own GEMM shape (256 x 256 x 256): the ceiling that per-op overhead keeps it from."""
    return matmul_gflops(seconds, size=256, dtype=dtype, warmup=10)


def machine() -> dict:
    model = next((ln.split(":", 1)[1].strip() for ln in Path("/proc/cpuinfo").read_text().splitlines()
                  if ln.startswith("model name")), platform.processor()) if Path("/proc/cpuinfo").exists() else platform.processor()
    flags = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    return {"cpu_model": model, "cpus": os.cpu_count(), "avx512_bf16": "avx512_bf16" in flags, "amx_bf16": "amx_bf16" in flags,
            "torch": torch.__version__, "cuda": torch.cuda.get_device_name(0) if torch.cuda.is_available() else None}


def real_training(episodes: int, threads: int, overrides: tuple[str, ...] = ()) -> dict:
    from leaper.compose import compose_typed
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
                   "batch_size": cfg.agent.batch_size, "hidden": cfg.agent.hidden, "layers": cfg.agent.layers,
                   "update": cfg.agent.update, "device": cfg.train.device},
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="update rates only (under ~3 minutes), no real training")
    ap.add_argument("--threads", type=int, default=None,
                    help="torch and MuJoCo threads (default 1 with --quick: on a loaded 2-core machine two threads "
                         "spin at barriers and a 2-thread run took 7 minutes; 2 otherwise)")
    ap.add_argument("--seconds", type=float, default=None, help="time budget of the interleaved update rounds per device "
                                                                 "(default 60 with --quick, 200 otherwise)")
    ap.add_argument("--devices", nargs="*", default=None, help="default: cpu, and cuda when one is present")
    ap.add_argument("--compile", action="store_true", help="also measure agent.compile=true (its first compile takes minutes)")
    ap.add_argument("--episodes", type=int, default=60, help="training episodes of the real-training measurement")
    ap.add_argument("--out", type=Path, default=None,
                    help="default: results/train_throughput_quick.json with --quick, results/train_throughput.json otherwise")
    ap.add_argument("--schedules", nargs="*", default=["4x40"],
                    help="also measure these envs x updates-per-cycle schedules in the same run (4x40: baselines' two workers)")
    args = ap.parse_args(argv)
    args.threads = args.threads if args.threads is not None else (1 if args.quick else 2)
    torch.set_num_threads(args.threads)
    devices = args.devices or ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
    seconds = args.seconds if args.seconds is not None else (60.0 if args.quick else 200.0)
    out = args.out or RESULTS / ("train_throughput_quick.json" if args.quick else "train_throughput.json")
    t0 = time.perf_counter()
    result = {"benchmark": "train_throughput", "quick": args.quick, "threads": args.threads, "device": devices[0],
              "load_at_start": os.getloadavg(), **machine(),
              "matmul_256_gflops": {"fp32": matmul_256_gflops(), "bf16": matmul_256_gflops(torch.bfloat16)}}
    by_device = {d: update_rates(seconds / len(devices), d, compile=args.compile) for d in devices}
    result.update({k: by_device[devices[0]][k] for k in ("leaper_updates_per_s", "torchrl_eager_updates_per_s", "plain_eager_updates_per_s")})
    result["by_device"] = by_device
    result["targets"] = {"leaper_vs_torchrl_eager_min": 2.0, "leaper_vs_plain_eager_min": 1.5}
    if not args.quick:
        result["matmul_gflops"] = matmul_gflops()
        result["training"] = real_training(args.episodes, args.threads)  # the shipped defaults (TrainCommand's defaults)
        result["training_torchrl_update"] = real_training(args.episodes, args.threads, ("agent.update=torchrl",))
        result["schedules"] = {}
        for sched in args.schedules:  # side by side in this process, so their ratio is not the machine's noise
            envs, updates = sched.split("x")
            result["schedules"][sched] = real_training(args.episodes, args.threads,
                                                       (f"train.num_envs={envs}", f"train.updates_per_cycle={updates}"))
        plain = result["plain_eager_updates_per_s"]
        for r in [result["training"], result["training_torchrl_update"], *result["schedules"].values()]:
            # a 5000-episode run's gradient updates alone at the plain fp32 eager rate: a floor for that path
            r["plain_torch_updates_only_5000_episodes_s"] = 5000 * r["config"]["updates_per_cycle"] / r["config"]["num_envs"] / plain
        result["targets"]["projected_5000_episode_run_s_max"] = 900
    result["load_at_end"] = os.getloadavg()
    result["wall_s"] = round(time.perf_counter() - t0, 1)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
