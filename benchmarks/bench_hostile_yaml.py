"""How fast hostile scenario files are refused: wall time of ``rectform validate`` on each
document of tests/sim/scenario/test_hostile.py, and on two slow-to-parse ones.

    .venv/bin/python benchmarks/bench_hostile_yaml.py [--repeat R] [--no-subprocess]

"in-process" is ``sim.cli.main(["validate", FILE])`` with everything imported (best of
``--repeat``): the cost of reading, parsing and refusing the file. "subprocess" is
``python -m sim.cli validate FILE`` as a user runs it, start-up and imports included;
"python -c 'import sim.cli'" is printed first as that start-up's share. The load average is
printed before and after: the machine may be shared. Two extra documents show the worst
cost the limits leave: a flat document that passes 100,000 nodes without an alias (refused
once it has been parsed that far), and a 90,000-item list whose items are all wrong (50
errors reported, the rest counted).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from sim.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _documents() -> dict[str, Callable[[], bytes]]:
    """The test's hostile documents (one source for both), and the two slow ones."""
    path = ROOT / "tests" / "sim" / "scenario" / "test_hostile.py"
    spec = importlib.util.spec_from_file_location("test_hostile", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    docs = {name: make for name, (make, _) in module.HOSTILE.items()}
    hexagon = (ROOT / "tests" / "data" / "hexagon.yaml").read_text()
    docs["flat, 60000 keys (no alias)"] = lambda: (
        "description: x\n" + "".join(f"k{k}: {k}\n" for k in range(60_000))).encode()
    docs["90000 wrong items"] = lambda: hexagon.replace(
        "  circulant: [1, 2]", "  in_neighbours: [[" + ", ".join(["x"] * 90_000) + "]]").encode()
    return docs


def _in_process(path: Path, repeat: int) -> tuple[int, float, str]:
    best, code, err = float("inf"), -1, ""
    for _ in range(repeat):
        out = io.StringIO()
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(out):
            code = main(["validate", str(path)])
        best = min(best, time.perf_counter() - t0)
        err = out.getvalue()
    return code, best, err.splitlines()[0] if err else ""


def _subprocess(args: list[str]) -> tuple[int, float]:
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, *args], capture_output=True, timeout=600)
    return done.returncode, time.perf_counter() - t0


def main_() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-subprocess", action="store_true")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}")
    if not args.no_subprocess:
        _, start = _subprocess(["-c", "import sim.cli"])
        print(f"python -c 'import sim.cli': {start:.2f} s")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, make in _documents().items():
            path = Path(tmp) / "hostile.yaml"
            data = make()
            path.write_bytes(data)
            code, wall, first = _in_process(path, args.repeat)
            sub = "" if args.no_subprocess else \
                f"{_subprocess(['-m', 'sim.cli', 'validate', str(path)])[1]:.2f}"
            rows.append((name, f"{len(data)}", str(code), f"{wall:.3f}", sub,
                         first.replace(str(path), "FILE")[:90]))
    head = ("document", "bytes", "exit", "in-process s", "subprocess s", "first error line")
    widths = [max(len(r[c]) for r in [head, *rows]) for c in range(len(head))]
    for r in [head, *rows]:
        print("  ".join(x.ljust(w) for x, w in zip(r, widths, strict=True)))
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main_()
