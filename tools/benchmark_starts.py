"""Validate every dev and test start of a benchmark suite and write what the validation
found beside its manifest (``sim/benchmark/<suite>.starts.json``), so that generating the
released episodes runs no reference run (docs/benchmark.md, "Validation").

    python -m tools.benchmark_starts [--suite formation-v1]

Run it after any change of the manifest (which makes a new suite version); the tests
check that the file belongs to the manifest and re-validate a sample of it. The file is
rewritten after every start, so an interrupted run goes on where it stopped when run
again with the same manifest.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from sim.benchmark.suite import draw_starts, load_suite
from sim.core.io import atomic_path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="formation-v1")
    args = parser.parse_args()
    suite = load_suite(args.suite)
    path = ROOT / "sim" / "benchmark" / f"{suite.name}.starts.json"
    starts: dict[str, dict[str, float]] = {}
    if path.is_file():
        old = json.loads(path.read_text(encoding="utf-8"))
        if old.get("manifest_sha256") == suite.manifest_sha256:
            starts = old["starts"]  # the same manifest: go on where it stopped
    t0 = time.perf_counter()
    for key, entry in draw_starts(suite, done=set(starts)):
        starts[key] = entry
        with atomic_path(path) as tmp:
            tmp.write_text(json.dumps({"suite": suite.name,
                                       "manifest_sha256": suite.manifest_sha256,
                                       "starts": starts}, indent=1, sort_keys=True) + "\n",
                           encoding="utf-8")
        print(f"{key}: {entry['redraws']} redraws, t_ref {entry['t_ref']:g} s", flush=True)
    redrawn = sum(v["redraws"] for v in starts.values())
    print(f"{path.relative_to(ROOT)}: {len(starts)} starts, {redrawn} redraws, "
          f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
