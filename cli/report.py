"""`leaper report RUN_OR_SWEEP_FOLDER... [--out DIR] [--threshold 0.8] [--into FILE.md ...] [--by-plan]`

Finds every run below the given folders by its saved config and artifacts, and writes report.md
with the paper's figures (PNG and SVG) and tables. Examples:
  leaper report outputs/multirun/train/2026-12-12/10-00-00
  leaper report outputs/multirun --out results/report
  leaper report benchmarks/results/env1_s0 --into README.md   # also rewrite README's headline block
  leaper report benchmarks/results/env3_s*/leaper benchmarks/results/env3_plan_swap_329407e --by-plan   # a curve per plan
"""

from __future__ import annotations

import argparse
import shutil
import sys

from leaper.errors import LeaperError


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(prog="leaper report", description=__doc__.split("\n\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__.split("Examples:")[1])
    ap.add_argument("paths", nargs="+", help="run folders, sweep folders, or folders above them")
    ap.add_argument("--out", default=None, help="output folder (default: <first path>/report)")
    ap.add_argument("--threshold", type=float, default=0.8, help="success rate for 'episodes to success' (default 0.8)")
    ap.add_argument("--into", action="append", default=[], metavar="FILE",
                    help="also write the headline table into FILE's headline block (repeatable)")
    ap.add_argument("--by-plan", action="store_true",
                    help="group LeaPER runs by the plan they trained from (its content), not by the planner settings "
                         "that made it: runs of several learner seeds on one plan form one curve")
    args = ap.parse_args(argv)
    from pathlib import Path

    for p in args.paths:
        if not Path(p).is_dir():
            print(f"leaper report: error: {p} is not a folder; give run or sweep folders", file=sys.stderr)
            sys.exit(2)
    if not 0 < args.threshold <= 1:
        print(f"leaper report: error: --threshold={args.threshold}: must be in (0, 1]", file=sys.stderr)
        sys.exit(2)
    out = Path(args.out) if args.out else Path(args.paths[0]) / "report"
    command = "leaper report " + " ".join(argv)
    try:
        md = _report_into(args, out, command)
    except LeaperError as exc:
        print(f"leaper report: error: {exc}", file=sys.stderr)
        sys.exit(exc.exit_code)
    print(f"report: {md}")


def _report_into(args, out, command: str):
    """The report, then its headline into every --into file. The files and the runs are checked before
    anything is written; the files are written beside their targets and renamed over them only once all
    are written (each rename atomic), so a failure leaves every --into file as it was."""
    from pathlib import Path

    from leaper.analysis.report import replace_headline_block

    targets, pending = {}, []
    try:
        for f in map(Path, args.into):
            if not f.is_file():
                raise LeaperError(f"--into {f}: no such file; give an existing Markdown file with a headline block")
            target = f.resolve()  # a symlinked README stays a symlink: its target is rewritten
            text = target.read_text()
            replace_headline_block(text, [], command, where=f"--into {f}")  # its markers, checked now
            targets[f] = target, text
        md, headline = build_report(args.paths, out, args.threshold, need_headline=bool(targets), by_plan=args.by_plan)
        for f, (target, text) in targets.items():
            tmp = target.with_name(f".{target.name}.leaper-report.tmp")
            pending.append(tmp)
            tmp.write_text(replace_headline_block(text, headline, command, where=f"--into {f}"))
            shutil.copymode(target, tmp)
        for (f, (target, _)), tmp in zip(targets.items(), pending):
            tmp.replace(target)
            print(f"headline: {f}")
        return md
    except OSError as exc:
        raise LeaperError(f"--into: cannot read or write {exc.filename}: {exc.strerror}") from None
    finally:
        for tmp in pending:  # what is left of a write that failed (a renamed one is gone already)
            if tmp.is_file() and not tmp.is_symlink():
                tmp.unlink()


def build_report(paths, out, threshold: float = 0.8, need_headline: bool = False, by_plan: bool = False):
    """Write the report folder `out`; return its report.md and the headline table's lines.

    The folder is built beside `out` and renamed into place, so a failed report never leaves a
    half-written one (and an existing report stays until the new one is complete).
    """
    import tempfile
    from pathlib import Path

    from leaper.analysis.report import compose_report
    from leaper.viz.report_figures import draw

    report = compose_report(paths, threshold, need_headline, by_plan)
    out = Path(out)
    tmp = Path(tempfile.mkdtemp(prefix=".report.", dir=out.parent if out.parent.exists() else None))
    try:
        for figure in report.figures:
            draw(figure, tmp)
        (tmp / "report.md").write_text(report.markdown)
        if out.exists():
            shutil.rmtree(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(tmp), str(out))
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return out / "report.md", report.headline
