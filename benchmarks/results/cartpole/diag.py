"""Diagnostic: train one mixture, print the success curve. Usage: diag.py key=val ... (env.*, agent.*, ablate.*, mix=S,U,O, seed=)"""
import sys, time, json, dataclasses
import numpy as np, torch
torch.set_num_threads(1)
from leaper.envs.cartpole import CartPoleConfig, CartPoleEnv
from leaper.learning.config import AgentConfig
from leaper.ablation.config import AblationConfig
from leaper.ablation.optimal import optimal_state_distribution
from leaper.ablation.study import kl_reference
from leaper.ablation.training import train_mixture

env_kw, ag_kw, ab_kw = {}, dict(hidden=64, layers=2, random_eps=0.1, noise_std=0.1, action_l2=1.0), dict(episodes=300)
mix, seeds, tag = "1,0,0", "0", ""
VERBOSE = False
ROLL = False
for a in sys.argv[1:]:
    k, v = a.split("=", 1)
    try: val = json.loads(v)
    except Exception: val = v
    if k.startswith("env."): env_kw[k[4:]] = val
    elif k.startswith("agent."): ag_kw[k[6:]] = val
    elif k.startswith("ablate."): ab_kw[k[7:]] = val
    elif k == "mix": mix = v
    elif k == "seeds": seeds = v
    elif k == "tag": tag = v
    elif k == "v": VERBOSE = True
    elif k == "roll": ROLL = True
env_cfg = CartPoleConfig(**env_kw); agent_cfg = AgentConfig(**ag_kw); cfg = AblationConfig(**ab_kw)
w = dict(zip(("start", "uniform", "optimal"), map(float, mix.split(","))))
env = CartPoleEnv(env_cfg)
rng = np.random.default_rng(cfg.optimal.seed)
optimal, result = optimal_state_distribution(env, cfg.optimal, rng)
ref = kl_reference(optimal, env, cfg, rng)
out = []
for seed in map(int, seeds.split(",")):
    t0 = time.time()
    from leaper.ablation.training import reset_mixture, train_config, KLCallback
    from leaper.ablation.distributions import OptimalStates
    from leaper.learning.trainer import Trainer
    opt = OptimalStates(optimal.trajectories, success=np.ones(len(optimal.trajectories), dtype=bool))
    tenv = CartPoleEnv(env_cfg, num_envs=cfg.num_envs, seed=seed)
    eenv = CartPoleEnv(env_cfg, num_envs=cfg.eval_episodes, seed=seed + 1_000_003)
    tr = Trainer(tenv, eenv, reset_mixture(tenv, opt, w), agent_cfg, train_config(cfg), seed=seed,
                 callbacks=[KLCallback(env_cfg, ref, cfg.eval_episodes, seed)], meta={"env": "cartpole"})
    curve = tr.train()
    if VERBOSE:
        for p in curve: print("  ", {k: (round(v, 3) if isinstance(v, float) else v) for k, v in p.items() if k in ("episodes","success_rate","train_success_rate","eval_goal_distance_m","q_mean","loss_value","loss_actor","kl")})
    s = " ".join(f"{p['success_rate']:.2f}" for p in curve)
    k = " ".join(f"{p['kl']:.1f}" for p in curve)
    print(f"{tag} mix={mix} seed={seed} {time.time()-t0:.0f}s succ: {s}\n   kl: {k}", flush=True)
    if ROLL:
        pol = tr.policy(); e = CartPoleEnv(env_cfg, num_envs=4, seed=123); o = e.reset()
        for t in range(env_cfg.horizon):
            a = pol.act(o["observation"], o["desired_goal"]); st = e.step(a)
            o = {"observation": st.obs, "desired_goal": st.desired_goal}
            print(f"   t={t+1:2d} " + " | ".join(f"x={x[0]:+.2f} v={x[1]:+.2f} th={x[2]:+.2f} w={x[3]:+.2f} u={u[0]:+5.1f}" for x, u in zip(e.get_states(), a)))
    out.append(dict(seed=seed, curve=[{k: v for k, v in p.items() if isinstance(v, (int, float))} for p in curve]))
json.dump(dict(argv=sys.argv[1:], runs=out), open(f"/work/main/outputs/cartpole_study/diag_{tag or 'x'}.json", "w"))
