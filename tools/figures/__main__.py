"""``python -m tools.figures [--check]``: write (or check) the figures of README.md and docs/
from the committed run records (``make figures``; docs/reproducibility.md)."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from tools.figures.blocks import stale, write
from tools.figures.comparison import EXAMPLE_RECORDS, RECORDS
from tools.figures.contenders import KEPT, SWEEP_RECORDS, store_merged


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.figures", description=__doc__)
    ap.add_argument("--check", action="store_true",
                    help="write nothing; exit 1 naming each figure that differs")
    ap.add_argument("--root", type=Path, default=Path("."), help="the repository")
    ap.add_argument("--store-comparisons", type=Path, metavar="DIR",
                    help="first store DIR/*/compare.json as the comparison records, those "
                         "of one scenario merged (make comparison)")
    ap.add_argument("--store-examples", type=Path, metavar="DIR",
                    help="first store DIR/*/compare.json as the records of docs/examples/, "
                         "those of one scenario merged (make comparison)")
    ap.add_argument("--store-sweeps", type=Path, metavar="DIR",
                    help="first merge DIR/*/compare.json, by scenario, into the sweep "
                         "records of docs/examples/sweeps/ (make comparison)")
    args = ap.parse_args(argv)
    for given, folder, keep in ((args.store_comparisons, RECORDS, ()),
                                (args.store_examples, EXAMPLE_RECORDS, ()),
                                (args.store_sweeps, SWEEP_RECORDS, KEPT)):
        if given is None:
            continue
        parts: dict[str, list[Path]] = {}
        for f in sorted(given.glob("*/compare.json")):
            name = json.loads(f.read_text(encoding="utf-8"))["scenario"]
            parts.setdefault(name, []).append(f)
        for group in parts.values():
            print(f"stored {store_merged(group, args.root, folder, keep)}")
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
