"""The certificate record of the shipped scenarios: ``python -m tools.certificate_record``.

Runs :func:`~sim.certificates.runs.certify` on every ``scenarios/*.yaml`` and writes
``scenarios/certificates.json``: per scenario the SHA-256 of its validated content (so a
stale record shows) and its certificates. The test suite checks that every certificate a
shipped scenario claims is in the record and discriminates, and replays one scenario's
controls against it.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from sim.batch.rows import digest
from sim.certificates.runs import certify, claimed
from sim.certificates.verdict import lines, problems
from sim.core.io import atomic_path
from sim.scenario import load

__all__ = ["RECORD", "SCENARIOS", "build_record", "check_record", "main"]

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
RECORD = SCENARIOS / "certificates.json"


def build_record(files: Sequence[Path], workers: int | None = None) -> dict[str, Any]:
    """The record of ``files``: ``{name: {sha256, certificates}}`` and the ``controls``."""
    out: dict[str, Any] = {"scenarios": {}}
    for f in files:
        sc = load(f)
        found = certify(f.read_text(encoding="utf-8"), str(f), sc, workers=workers)
        name = sc.name or f.stem
        out["scenarios"][name] = {"sha256": digest(sc), "certificates": found["certificates"]}
        out["controls"] = found["perturbation"]["randomize"]
        for line in lines(name, found["certificates"]):
            print(line, flush=True)
    return out


def check_record(record: Mapping[str, Any], files: Sequence[Path]) -> list[str]:
    """What is wrong with ``record`` for ``files``, one line each (empty: nothing): a
    scenario missing or changed since the record, a claimed certificate not recorded, or
    one that does not discriminate."""
    out = []
    for f in files:
        sc = load(f)
        name = sc.name or f.stem
        entry = record["scenarios"].get(name)
        if entry is None:
            out.append(f"{name}: not in the record")
            continue
        if entry["sha256"] != digest(sc):
            out.append(f"{name}: changed since the record (python -m tools.certificate_record)")
        certs = entry["certificates"]
        if sorted(certs) != sorted(claimed(sc)):
            out.append(f"{name}: claims {sorted(claimed(sc))}, the record has {sorted(certs)}")
        out.extend(f"{name}: {line}" for line in problems(certs))
    return out


def main() -> int:
    """Write the record of the shipped scenarios."""
    record = build_record(sorted(SCENARIOS.glob("*.yaml")))
    with atomic_path(RECORD) as tmp:
        tmp.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    print(f"record: {RECORD}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
