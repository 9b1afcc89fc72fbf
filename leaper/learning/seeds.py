"""Several seeds in one process: K independent Trainers whose gradient steps run as one stacked update.

`leaper train seeds=[0,1,2,3]` trains the K learners that `seed=0` ... `seed=3` would train in K
processes, side by side: each keeps its own envs, HER buffer, normalisers, reset draws, optimiser
state and run folder. What they share is the update: each cycle, every seed draws its own batches,
then one call makes the cycle's n gradient steps for all K at once, `ddpg.fused_step_grads` mapped
over the seeds with `torch.func.vmap` (matrix products become batched ones) and the K Adams stepped
by one fused kernel on the stacked parameters. The arithmetic is each seed's own; only float rounding
differs from a separate run (batched and single matrix products round differently), which
tests/test_seeds.py holds to a tolerance.

The seeds must not see each other through the global generators: torch's (exploration noise,
buffer sampling, initialisation), numpy's and Python's. `GlobalRNG` keeps each seed's own state
and swaps it in around everything that seed does, so each seed draws exactly the numbers its own
process would.

Where it pays (`train.seed_update`, benchmarks/seed_batch_throughput.py): the stacked update
amortises per-operation overhead and fills a wide device (a GPU). On a CPU in fp32 the single-seed
matrix products are already compute-bound and batched ones are slower than K single ones, so there
`auto` runs each seed's own fused update on a thread per core instead (`SeedBatch`); with
`agent.update=torchrl` or `agent.compile=true` the updates run in turn, since those paths define or
compile the single-seed update.
"""

from __future__ import annotations

import random
import time
from contextlib import contextmanager
from typing import NamedTuple

import numpy as np
import torch
from torch.func import vmap

from leaper.errors import ConfigError
from leaper.learning.ddpg import (ADAM_HYPERPARAMETERS, FusedHERDDPGUpdate, fused_adam_hyperparameters, fused_step_grads,
                                  linears, step_outputs)


class GlobalRNG:
    """One seed's state of the global generators (torch CPU and CUDA, numpy, Python), swapped in by `active`."""

    def __init__(self):
        self.state = self._capture()

    @staticmethod
    def _capture():
        cuda = torch.cuda.get_rng_state_all() if torch.cuda.is_available() and torch.cuda.is_initialized() else None
        return torch.get_rng_state(), cuda, np.random.get_state(), random.getstate()

    @contextmanager
    def active(self):
        cpu, cuda, np_state, py_state = self.state
        torch.set_rng_state(cpu)
        if cuda is not None:
            torch.cuda.set_rng_state_all(cuda)
        np.random.set_state(np_state)
        random.setstate(py_state)
        try:
            yield
        finally:
            self.state = self._capture()


def _adam_hyperparameters(fused: list[FusedHERDDPGUpdate], name: str) -> dict:
    """The Adam hyperparameters of optimiser `name` (actor_opt or critic_opt), the same in every seed."""
    hps = set()
    for f in fused:
        opt = getattr(f, name)
        (group,) = opt.param_groups
        hp = fused_adam_hyperparameters(opt, group)
        if hp is None:
            raise ConfigError("seeds=[...]: the stacked update needs fused Adam without amsgrad/maximize (the agent's)")
        hps.add(hp)
    if len(hps) != 1:
        raise ConfigError("seeds=[...]: every seed must have the same optimiser settings")
    return dict(zip(ADAM_HYPERPARAMETERS, hps.pop()))


def _adam_state(opt: torch.optim.Optimizer, p: torch.Tensor) -> dict:
    """p's Adam state, created as `Adam(fused=True)` creates it on its first step when it has none yet."""
    state = opt.state[p]
    if not state:
        state["step"] = torch.zeros((), dtype=torch.float32, device=p.device)
        state["exp_avg"] = torch.zeros_like(p, memory_format=torch.preserve_format)
        state["exp_avg_sq"] = torch.zeros_like(p, memory_format=torch.preserve_format)
    return state


_vmapped_step = vmap(fused_step_grads, in_dims=(0, 0, 0, 0, 0, None))


@torch.no_grad()
def stacked_fused_update(fused: list[FusedHERDDPGUpdate], inputs: list[tuple[torch.Tensor, ...]], n: int) -> list[dict]:
    """n gradient steps for each of K seeds at once: seed k's `FusedHERDDPGUpdate` on its `inputs[k]`
    (`Agent.fused_inputs`), as K calls of `fused[k](*inputs[k], n)` would make them. The K seeds'
    parameters and Adam moments are stacked for the cycle and written back at its end. Returns each
    seed's loss outputs of its last step."""
    K = len(fused)
    ys = [f.bellman_targets(r, nt, no, ng) for f, (_, _, _, r, nt, no, ng) in zip(fused, inputs)]
    og = torch.stack([torch.cat([o, g], 1) for o, g, *_ in inputs])
    action = torch.stack([x[2] for x in inputs])
    y = torch.stack(ys)
    B = og.shape[1] // n
    actor, critic = (_StackedNet.of(fused, *names) for names in (("actor_network_params", "actor_net", "actor_opt"),
                                                                  ("value_network_params", "critic_net", "critic_opt")))
    action_l2 = fused[0].action_l2
    actor_linears, critic_linears = actor.linears(), critic.linears()  # the stacked tensors, stepped in place
    for i in range(n):
        rows = slice(i * B, (i + 1) * B)
        g_actor, g_critic, q, pi, err = _vmapped_step(og[:, rows], action[:, rows], y[:, rows], actor_linears,
                                                      critic_linears, action_l2)
        actor.adam_step(g_actor)
        critic.adam_step(g_critic)
    actor.write_back()
    critic.write_back()
    return [step_outputs(q[k], pi[k], err[k], y[k, (n - 1) * B:], action_l2) for k in range(K)]


class _StackedNet(NamedTuple):
    """One network of K seeds for a cycle: each seed's parameter tensors (in `linears` order) and
    their Adam states, the same stacked along a new first axis, and the optimiser's hyperparameters."""

    per_seed: list[list[torch.Tensor]]
    states: list[list[dict]]
    params: list[torch.Tensor]
    exp_avg: list[torch.Tensor]
    exp_avg_sq: list[torch.Tensor]
    step: list[torch.Tensor]
    hp: dict

    @classmethod
    def of(cls, fused: list[FusedHERDDPGUpdate], params_of: str, net_of: str, opt_of: str) -> "_StackedNet":
        per_seed = [[t for pair in linears(getattr(f.loss, params_of), getattr(f, net_of)) for t in pair] for f in fused]
        states = [[_adam_state(getattr(f, opt_of), p) for p in ps] for f, ps in zip(fused, per_seed)]
        if len({float(s["step"]) for st in states for s in st}) != 1:
            raise ConfigError("seeds=[...]: the seeds' optimisers are at different steps (checkpoints of different runs?)")
        J = range(len(per_seed[0]))
        return cls(per_seed, states, [torch.stack([ps[j] for ps in per_seed]) for j in J],
                   [torch.stack([st[j]["exp_avg"] for st in states]) for j in J],
                   [torch.stack([st[j]["exp_avg_sq"] for st in states]) for j in J],
                   [states[0][j]["step"].clone() for j in J], _adam_hyperparameters(fused, opt_of))

    def linears(self) -> list[tuple[torch.Tensor, torch.Tensor]]:
        return list(zip(self.params[0::2], self.params[1::2]))

    def adam_step(self, grads) -> None:
        """One step of the K seeds' Adams at once (the elementwise kernel their own `.step()` runs)."""
        torch._foreach_add_(self.step, 1)
        torch._fused_adam_(self.params, [g for pair in grads for g in pair], self.exp_avg, self.exp_avg_sq, [], self.step,
                           amsgrad=False, maximize=False, grad_scale=None, found_inf=None, **self.hp)

    def write_back(self) -> None:
        """The stacked parameters and Adam states back into each seed's own tensors."""
        for k, (ps, st) in enumerate(zip(self.per_seed, self.states)):
            for j, p in enumerate(ps):
                p.copy_(self.params[j][k])
                st[j]["exp_avg"].copy_(self.exp_avg[j][k])
                st[j]["exp_avg_sq"].copy_(self.exp_avg_sq[j][k])
                st[j]["step"].copy_(self.step[j])


class SeedBatch:
    """K Trainers (one per seed, each with its `GlobalRNG`) trained in lockstep, cycle by cycle.

    `update` (train.seed_update) says how each cycle's gradient steps run:
    - `stacked`: all seeds' steps in one `stacked_fused_update` (the default on CUDA);
    - `threads`: each seed's own `FusedHERDDPGUpdate` on a pool of `workers` threads (torch at one
      intra-op thread each), submitted as soon as that seed has collected and drawn its batches, so
      the next seed's collection overlaps it (the default on a CPU; torch releases the GIL in its ops);
    - `sequential`: each seed's `Agent.update_cycle` in turn (any agent.update / agent.compile).
    All draws (exploration, reset sources, HER sampling) stay on the main thread in the seed's own
    generators; the updates draw nothing, so the threads cannot change which numbers a seed sees.
    """

    MODES = ("stacked", "threads", "sequential")

    def __init__(self, trainers: list, rngs: list[GlobalRNG], update: str = "auto", workers: int = 2):
        if len(trainers) != len(rngs) or not trainers:
            raise ValueError("one GlobalRNG per trainer")
        self.trainers, self.rngs, self.workers = list(trainers), list(rngs), max(1, int(workers))
        fused = {(t.agent.cfg.update, t.agent.cfg.compile) for t in trainers} == {("fused", False)}
        if update in ("stacked", "threads") and not fused:
            raise ConfigError(f"train.seed_update={update} needs agent.update=fused and agent.compile=false "
                              "(or train.seed_update=sequential)")
        if update == "auto":
            update = ("stacked" if trainers[0].agent.device.type == "cuda" else "threads") if fused else "sequential"
        if update not in self.MODES:
            raise ConfigError(f"train.seed_update={update}: must be auto, {', '.join(self.MODES)}")
        self.mode = update

    def within(self, k: int, fn, *args, **kwargs):
        """fn(*args) with seed k's global generators."""
        with self.rngs[k].active():
            return fn(*args, **kwargs)

    def train(self, episodes: int, should_stop=lambda: False) -> None:
        from concurrent.futures import ThreadPoolExecutor

        threads = torch.get_num_threads()
        # torch's intra-op thread count is per thread (OpenMP): each worker sets its own to one.
        pool = ThreadPoolExecutor(self.workers, initializer=torch.set_num_threads, initargs=(1,)) if self.mode == "threads" else None
        if pool is not None:
            torch.set_num_threads(1)  # parallel across seeds instead of inside each matrix product
        try:
            self._train(episodes, should_stop, pool)
        finally:
            if pool is not None:
                pool.shutdown()
                torch.set_num_threads(threads)

    def _train(self, episodes: int, should_stop, pool) -> None:
        ts, n = self.trainers, self.trainers[0].cfg.updates_per_cycle
        for k, t in enumerate(ts):
            self.within(k, t.start_clock)
        while True:
            # Every seed evaluates when due; all stop together (equal episode counts, one stop signal).
            going = [self.within(k, t.begin_cycle, episodes, should_stop) for k, t in enumerate(ts)]
            if not all(going):
                break
            t0, collect0 = time.perf_counter(), sum(t.counters["collect_s"] for t in ts)
            rollouts, results = [], []
            for k, t in enumerate(ts):
                rollouts.append(self.within(k, t.collect))
                if self.mode == "sequential":
                    results.append(self.within(k, t.agent.update_cycle, t.buffer, n))
                else:
                    inputs = self.within(k, t.agent.cycle_inputs, t.buffer, n)
                    results.append(pool.submit(t.agent.fused, *inputs, n) if pool is not None else inputs)
            if self.mode == "stacked":
                outs = stacked_fused_update([t.agent.fused for t in ts], results, n)
            else:
                outs = [r.result() for r in results] if pool is not None else results
            for t in ts:
                t.agent.update_targets()
            # The cycle's time not spent collecting: the seeds' updates (overlapping collection with
            # `threads`) and their HER sampling; every seed counts the same.
            update_s = time.perf_counter() - t0 - (sum(t.counters["collect_s"] for t in ts) - collect0)
            for k, (t, rollout, out) in enumerate(zip(ts, rollouts, outs)):
                self.within(k, t.end_cycle, rollout, out, update_s)
