"""Several seeds in one process (`leaper train seeds=[...]`, leaper/learning/seeds.py) against
single-seed processes side by side: total seed-updates/s, in alternating rounds.

A seed-update is one gradient step of one seed's 3 x 256 actor and critic at batch 256 (Env 1's
sizes: 16-d observation, 2-d goal, 3-d action), its HER sampling included (one sample of 40 x 256
per seed and cycle, as `leaper train`). Variants, each round in turn:
- `stacked`: one process with K agents, `stacked_fused_update` (what seeds=[...] runs), `--threads` threads;
- `threads`: the same process and agents, each seed's own `FusedHERDDPGUpdate` on a pool of
  `--threads` threads at one torch thread each (train.seed_update=threads, the CPU default);
- `sequential`: each seed's update one after another at `--threads` torch threads
  (train.seed_update=sequential; what agent.compile=true or agent.update=torchrl run);
- `processes`: P single-seed processes started together (P = `--processes`, default the CPU count),
  one torch thread each, each timing its own cycles; their rates summed.
Targets: on a CPU, K = 4 in one process >= 1.3 x processes; on a GPU,
stacked K = 16 >= 8 x stacked K = 1 (`--device cuda --seeds 16` measures both K's).

  OMP_NUM_THREADS=1 .venv/bin/python benchmarks/seed_batch_throughput.py --seeds 4 --threads 2
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import statistics
import time
import warnings
from pathlib import Path

import torch

N = 40  # updates per cycle (train.updates_per_cycle)


def _setup(k: int, device: str):
    from leaper.envs.base import sparse_reward
    from leaper.learning.agent import Agent
    from leaper.learning.config import AgentConfig
    from leaper.learning.her import make_her_buffer
    from train_throughput import random_episodes

    agents, buffers = [], []
    for s in range(k):
        torch.manual_seed(s)
        data = random_episodes(400, seed=s)  # 20k transitions per seed
        buf = make_her_buffer(lambda ag, g: sparse_reward(ag, g, 0.05), 100_000, 256, k=4)
        buf.extend(data)
        a = Agent(AgentConfig().validate(), 16, 2, 3, horizon=50, device=device)
        a.update_normalisers(data)
        agents.append(a)
        buffers.append(buf)
    return agents, buffers


def _cycles(agents, buffers, stacked: bool, device: str, pool=None):
    from leaper.learning.seeds import stacked_fused_update

    sync = torch.cuda.synchronize if torch.device(device).type == "cuda" else (lambda: None)

    def cycle():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if stacked:
                stacked_fused_update([a.fused for a in agents], [a.cycle_inputs(b, N) for a, b in zip(agents, buffers)], N)
            elif pool is not None:  # as SeedBatch's threads mode: each seed's update submitted once its batches are drawn
                futures = [pool.submit(a.fused, *a.cycle_inputs(b, N), N) for a, b in zip(agents, buffers)]
                [f.result() for f in futures]
            else:
                for a, b in zip(agents, buffers):
                    a.update_cycle(b, N)
        for a in agents:
            a.update_targets()
        sync()
    return cycle


def _timed(cycle, seconds: float, seeds: int) -> tuple[float, float]:
    """(seed-updates/s, seconds measured) of repeating `cycle` for about `seconds`."""
    n, t0 = 0, time.perf_counter()
    while n < 1 or time.perf_counter() - t0 < seconds:
        cycle()
        n += 1
    dt = time.perf_counter() - t0
    return n * N * seeds / dt, dt


def _process_worker(seconds: float, queue) -> None:
    torch.set_num_threads(1)
    agents, buffers = _setup(1, "cpu")
    cycle = _cycles(agents, buffers, stacked=False, device="cpu")
    cycle()  # warm-up: Adam state, allocator
    queue.put("ready")
    queue.put(_timed(cycle, seconds, 1)[0])


def processes_rate(p: int, seconds: float) -> float:
    """Summed seed-updates/s of p single-seed processes (one thread each) running together."""
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    procs = [ctx.Process(target=_process_worker, args=(seconds, q)) for _ in range(p)]
    for pr in procs:
        pr.start()
    msgs = [q.get() for _ in range(2 * p)]
    for pr in procs:
        pr.join()
    return float(sum(m for m in msgs if m != "ready"))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=4, help="K seeds in the one process")
    ap.add_argument("--threads", type=int, default=os.cpu_count(), help="torch threads of the K-seed process")
    ap.add_argument("--processes", type=int, default=os.cpu_count(), help="single-seed processes side by side")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=12.0, help="per variant and round")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    agents, buffers = _setup(args.seeds, args.device)
    from concurrent.futures import ThreadPoolExecutor

    pool = ThreadPoolExecutor(args.threads, initializer=torch.set_num_threads, initargs=(1,))  # as SeedBatch
    variants = {"stacked": _cycles(agents, buffers, True, args.device),
                "sequential": _cycles(agents, buffers, False, args.device)}
    if args.device == "cpu":
        variants["threads"] = _cycles(agents, buffers, False, args.device, pool)
    if args.device == "cuda" and args.seeds > 1:
        one_a, one_b = _setup(1, args.device)
        variants["stacked_k1"] = _cycles(one_a, one_b, True, args.device)
    for f in variants.values():
        f()
    rates: dict[str, list[float]] = {k: [] for k in [*variants, "processes"] if k != "processes" or args.device == "cpu"}
    load = os.getloadavg()
    for _ in range(args.rounds):
        for k, f in variants.items():
            torch.set_num_threads(1 if k == "threads" else args.threads)
            rates[k].append(_timed(f, args.seconds, 1 if k == "stacked_k1" else args.seeds)[0])
        torch.set_num_threads(args.threads)
        if args.device == "cpu":
            torch.set_num_threads(1)  # while the worker processes run, this one only waits
            rates["processes"].append(processes_rate(args.processes, args.seconds))
            torch.set_num_threads(args.threads)
    med = {k: statistics.median(v) for k, v in rates.items()}
    out = {"benchmark": "seed_batch_throughput", "device": args.device, "seeds": args.seeds, "threads": args.threads,
           "processes": args.processes if args.device == "cpu" else None, "rounds": args.rounds, "seconds": args.seconds,
           "cpu_model": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
           "load_at_start": list(load), "load_at_end": list(os.getloadavg()),
           "seed_updates_per_s": med, "per_round": rates,
           "stacked_vs_sequential": med["stacked"] / med["sequential"]}
    try:
        with open("/proc/cpuinfo") as f:
            out["cpu_model"] = next(ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    if "processes" in med:
        out["stacked_vs_processes"] = med["stacked"] / med["processes"]
        out["threads_vs_processes"] = med["threads"] / med["processes"]
    if "stacked_k1" in med:
        out["stacked_vs_one_seed"] = med["stacked"] / med["stacked_k1"]
    text = json.dumps(out, indent=1)
    print(text)
    if args.out is not None:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
