"""Control steps per second of the batched MuJoCo env vs a raw `mj_step` loop on the same model.

Measured side by side in one process (the machine is shared and noisy), for B = 1, 8, 32:
- raw_1t: `mj_step(m, d, nstep=substeps)` over B MjData, one thread, nothing else;
- env_1t: `RearrangementEnv.step` with one thread (all of the env's own work: clipping, fault
  checks, observations, rewards);
- env_2t: `RearrangementEnv.step` with two worker threads (mj_step releases the GIL);
- rollout_2t: `mujoco.rollout` with two threads, a reference for what MuJoCo's own batching gives.
Targets (the project's env-throughput goals; docs/benchmarks.md): env overhead = raw_1t / env_1t - 1 <= 25 % at B >= 8; env_2t >= 1.5 x raw_1t at B >= 8.

    python benchmarks/env_throughput.py [--env env1] [--seconds 3] [--out results.json]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import mujoco
import numpy as np
from mujoco import rollout

from leaper.config import scene_config
from leaper.envs.rearrangement import RearrangementEnv
from leaper.io import json_text, write_text_atomic
from leaper.scene import Scene


def rate(fn, steps_per_call: int, seconds: float) -> float:
    fn()  # warm up
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        fn()
        n += 1
    return n * steps_per_call / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--env", default="env1")
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--batches", default="1,8,32")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    scene = Scene.from_config(scene_config(args.env))
    rng = np.random.default_rng(0)
    results = []
    for B in (int(b) for b in args.batches.split(",")):
        starts = scene.sample_start(rng, B)
        actions = rng.uniform(-1, 1, size=(B, 3)) * scene.action_limits * [0.3, 1.0, 0.2]
        envs = {t: RearrangementEnv(scene, num_envs=B, seed=0, randomise=False, threads=t) for t in (1, 2)}
        row = {"B": B}
        # Restart episodes regularly so the bodies stay in contact-rich, on-table states.
        for t, env in envs.items():
            env.reset(states=starts)
            def env_step(env=env):
                if env.t[0] >= 20:
                    env.reset(states=starts)
                env.step(actions)
            row[f"env_{t}t"] = rate(env_step, B, args.seconds)
        m = envs[1].nominal
        datas = [mujoco.MjData(m) for _ in range(B)]
        for d, s in zip(datas, starts):
            envs[1].layout.write_state(d.qpos, s, scene.cube_size)
            mujoco.mj_forward(m, d)
        init = [(d.qpos.copy(), d.qvel.copy()) for d in datas]
        counter = [0]
        def raw_step():
            counter[0] += 1
            for d, a, (q, v) in zip(datas, actions, init):
                if counter[0] % 20 == 0:
                    d.qpos[:], d.qvel[:] = q, v
                d.ctrl[:] = a
                mujoco.mj_step(m, d, nstep=envs[1].substeps)
        row["raw_1t"] = rate(raw_step, B, args.seconds)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state0 = np.empty((B, mujoco.mj_stateSize(m, spec)))
        for i, d in enumerate(datas):
            mujoco.mj_getState(m, d, state0[i], spec)
        ctrl = np.repeat(actions[:, None, :], envs[1].substeps, axis=1)
        with rollout.Rollout(nthread=2) as r:
            rd = [mujoco.MjData(m) for _ in range(2)]
            row["rollout_2t"] = rate(lambda: r.rollout(m, rd, state0, ctrl), B, args.seconds)
        row["env_overhead_1t"] = row["raw_1t"] / row["env_1t"] - 1
        row["env_2t_over_raw_1t"] = row["env_2t"] / row["raw_1t"]
        results.append(row)
        for env in envs.values():
            env.close()
    out = {
        "benchmark": "env_throughput",
        "env": args.env,
        "unit": "control steps/s (0.1 s = 50 MuJoCo substeps each)",
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "mujoco": mujoco.__version__},
        "load_avg_1m": os.getloadavg()[0],
        "results": results,
        "targets": {"env_overhead_1t_max": 0.25, "env_2t_over_raw_1t_min": 1.5, "at_B_ge": 8},
    }
    text = json_text(out)
    print(text, end="")
    if args.out:
        write_text_atomic(args.out, text)  # whole or not at all: no half-written result


if __name__ == "__main__":
    from leaper.cli.common import run_script

    run_script(main)
