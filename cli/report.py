"""`leaper report`."""

import sys


def main(argv: list[str]) -> None:
    print("leaper report: error: not built yet (issue #7)", file=sys.stderr)
    sys.exit(2)
