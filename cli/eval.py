"""`leaper eval`: the success rate of a controller under randomised physics.

Examples:
  leaper eval env=env1 controller=open_loop plan=outputs/plan/<date>/<time>/plan.npz eval.episodes=100
  leaper eval env=env1 controller=ilqr plan=<plan.npz> eval.obs_noise=true eval.action_delay=1
  leaper eval env=env2 controller=policy checkpoint=outputs/train/<date>/<time>
"""

from leaper.cli.common import INFO_FLAGS, _job_overrides, compose_typed, fail, hydra_command
from leaper.config import EvalCommand
from leaper.errors import LeaperError


def work(cfg: EvalCommand, run_dir):
    from leaper.evaluation import run_eval

    r = run_eval(cfg, run_dir)
    print(f"leaper eval: {r.controller} on {r.env}: success {r.successes}/{r.episodes} = {r.success_rate:.2f} "
          f"(90% CI {r.ci90_low:.2f}-{r.ci90_high:.2f}), mean final distance {r.mean_final_distance:.3f} m -> {run_dir}/eval.json")
    if cfg.eval.start == "plan":
        rows = r.by_start_index()
        hits = [row["start_index"] for row in rows if row["success_rate"] >= 0.5]
        print(f"leaper eval: from {len(rows)} of the plan's {r.settings['start_states']} reset states; success >= 0.5 from {len(hits)}"
              + (f", the earliest plan state {hits[0]}" if hits else "") + " (by_start_index in eval.json)")
    return r.success_rate


_hydra_main = hydra_command("eval", EvalCommand, work)


def main(argv: list[str]) -> None:
    # The inputs of every job (checkpoint, plan and its env) are checked before Hydra makes a run
    # folder; this is not in EvalCommand.validate because composing the bare config must work.
    if not any(a in INFO_FLAGS for a in argv):
        from leaper.evaluation import check_inputs

        try:
            for job in _job_overrides(argv):
                check_inputs(compose_typed("eval", EvalCommand, job))
        except LeaperError as exc:
            fail("eval", exc)
        except Exception:
            pass  # override syntax errors: reported by hydra_command's own validation below
    _hydra_main(argv)
