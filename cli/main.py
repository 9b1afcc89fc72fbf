"""`leaper`: the dispatcher over the subcommands.

Examples:
  leaper plan env=env2 planner.contact=weld seed=3
  leaper train env=env1 reset.alpha=0.5 seed=0 train.episodes=5000
  leaper train -m seed=0,1,2 reset.alpha=0,0.5 hydra/launcher=joblib
  leaper eval controller=policy checkpoint=outputs/train/<date>/<time>
  leaper report outputs/multirun/train/<date>/<time>
"""

from __future__ import annotations

import importlib
import sys

COMMANDS = {
    "plan": ("leaper.cli.plan", "PC-RRT: plan a push from x_I to the goal through a 2-D pymunk model (OMPL)"),
    "train": ("leaper.cli.train", "DDPG + HER in MuJoCo with planned episodic resets (reset.alpha)"),
    "eval": ("leaper.cli.eval", "success rate of a policy, the open-loop plan or iLQR under randomised physics"),
    "ablate": ("leaper.cli.ablate", "the CartPole study: reset mixtures of S, U and O, KL curves"),
    "report": ("leaper.cli.report", "figures and tables from run or multirun folders"),
}


def usage() -> str:
    lines = ["usage: leaper <command> [overrides...] [--help]", "", "commands:"]
    lines += [f"  {name:<8} {text}" for name, (_, text) in COMMANDS.items()]
    lines += ["", "Each of plan/train/eval/ablate is a Hydra app: `leaper <command> --help` lists its config groups;",
              "`-m` sweeps (hydra/launcher=joblib | submitit_local | submitit_slurm | ray).", "", __doc__.split("Examples:")[1].strip("\n")]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(usage())
        return
    command, rest = argv[0], argv[1:]
    if command not in COMMANDS:
        print(f"leaper: error: unknown command {command!r}; choose one of {', '.join(COMMANDS)}", file=sys.stderr)
        sys.exit(2)
    module = importlib.import_module(COMMANDS[command][0])
    module.main(rest)


if __name__ == "__main__":
    main()
