"""`leaper eval`: the success rate of a controller under randomised physics.

Examples:
  leaper eval env=env1 controller=open_loop plan=outputs/plan/<date>/<time>/plan.npz eval.episodes=100
  leaper eval env=env1 controller=ilqr plan=<plan.npz> eval.obs_noise=true eval.action_delay=1
  leaper eval env=env2 controller=policy checkpoint=outputs/train/<date>/<time>
"""

import sys

from leaper.cli.common import hydra_command
from leaper.config import EvalCommand


def check(cfg: EvalCommand) -> None:
    """Input errors of one job, raised before Hydra makes a run folder (not in EvalCommand.validate:
    composing the bare config, which names no checkpoint, must work)."""
    from leaper.cli.inputs import check_checkpoint, check_plan
    from leaper.cli.eval_job import check_inputs

    check_inputs(cfg)
    if cfg.controller.name == "policy":
        check_checkpoint(cfg.checkpoint, cfg.env)
    if cfg.plan is not None:
        check_plan(cfg.plan, cfg.env)


def knob_notes(cfg: EvalCommand) -> list[str]:
    """eval.randomise / eval.obs_noise follow env.randomisation.enabled / env.obs_noise.enabled (EvalConfig's defaults);
    one set to differ wins for this evaluation, and that is said rather than silently applied."""
    pairs = (("eval.randomise", cfg.eval.randomise, "env.randomisation.enabled", cfg.env.randomisation.enabled),
             ("eval.obs_noise", cfg.eval.obs_noise, "env.obs_noise.enabled", cfg.env.obs_noise.enabled))
    return [f"{key}={str(v).lower()} overrides {env_key}={str(env_v).lower()} for this evaluation"
            for key, v, env_key, env_v in pairs if v != env_v]


def work(cfg: EvalCommand, run_dir):
    from leaper.cli.eval_job import run_eval

    for note in knob_notes(cfg):
        print(f"leaper eval: {note}", file=sys.stderr)
    r = run_eval(cfg, run_dir)
    physics = "randomised" if r.settings["randomise"] else "nominal"
    print(f"leaper eval: {r.controller} on {r.env} ({physics} physics): success {r.successes}/{r.episodes} = {r.success_rate:.2f} "
          f"(90% CI {r.ci90_low:.2f}-{r.ci90_high:.2f}), mean final distance {r.mean_final_distance:.3f} m -> {run_dir}/eval.json")
    if cfg.eval.start == "plan":
        rows = r.by_start_index()
        hits = [row["start_index"] for row in rows if row["success_rate"] >= 0.5]
        print(f"leaper eval: from {len(rows)} of the plan's {r.settings['start_states']} reset states; success >= 0.5 from {len(hits)}"
              + (f", the earliest plan state {hits[0]}" if hits else "") + " (by_start_index in eval.json)")
    return r.success_rate


main = hydra_command("eval", EvalCommand, work, check=check)
