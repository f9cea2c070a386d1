"""``python -m tools.figures [--check]``: write (or check) the figures of README.md and docs/
from the committed run records (``make figures``; docs/reproducibility.md)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from tools.figures.blocks import stale, write
from tools.figures.comparison import EXAMPLE_RECORDS, RECORDS, store


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.figures", description=__doc__)
    ap.add_argument("--check", action="store_true",
                    help="write nothing; exit 1 naming each figure that differs")
    ap.add_argument("--root", type=Path, default=Path("."), help="the repository")
    ap.add_argument("--store-comparisons", type=Path, metavar="DIR",
                    help="first store DIR/*/compare.json as the comparison records "
                         "(make comparison)")
    ap.add_argument("--store-examples", type=Path, metavar="DIR",
                    help="first store DIR/*/compare.json as the records of docs/examples/ "
                         "(make comparison)")
    args = ap.parse_args(argv)
    for given, folder in ((args.store_comparisons, RECORDS),
                          (args.store_examples, EXAMPLE_RECORDS)):
        if given is not None:
            for f in sorted(given.glob("*/compare.json")):
                print(f"stored {store(f, args.root, folder)}")
    if args.check:
        problems = stale(args.root)
        for line in problems:
            print(f"stale: {line}", file=sys.stderr)
        return 1 if problems else 0
    for doc in write(args.root):
        print(f"wrote {doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
