"""`leaper report RUN_OR_SWEEP_FOLDER... [--out DIR] [--threshold 0.8] [--into FILE.md ...]`

Finds every run below the given folders by its saved config and artifacts, and writes report.md
with the paper's figures (PNG and SVG) and tables. Examples:
  leaper report outputs/multirun/train/2026-12-12/10-00-00
  leaper report outputs/multirun --out results/report
  leaper report benchmarks/results/env1_s0 --into README.md   # also rewrite README's headline block
"""

from __future__ import annotations

import argparse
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
    args = ap.parse_args(argv)
    from pathlib import Path

    from leaper.analysis.report import build_report, replace_headline_block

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
        # Every --into file is checked before anything is written, so a bad one leaves all of them (and the report) as they were.
        texts = {}
        for f in map(Path, args.into):
            if not f.is_file():
                raise LeaperError(f"--into {f}: no such file; give an existing Markdown file with a headline block")
            texts[f] = replace_headline_block(f.read_text(), ["(check)"], command, where=f"--into {f}")
        md, headline = build_report(args.paths, out, args.threshold)
        if texts and not headline:
            raise LeaperError(f"--into: no completed train runs under {', '.join(args.paths)}, so no headline table to write")
        for f in texts:
            tmp = f.with_name(f".{f.name}.tmp")
            tmp.write_text(replace_headline_block(f.read_text(), headline, command, where=f"--into {f}"))
            tmp.replace(f)  # atomic: a reader sees the old file or the new one
            print(f"headline: {f}")
    except LeaperError as exc:
        print(f"leaper report: error: {exc}", file=sys.stderr)
        sys.exit(exc.exit_code)
    print(f"report: {md}")
