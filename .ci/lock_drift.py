"""Print every installed package whose version differs from requirements.lock.

``make test-latest`` runs it before the suite, so that a failure of the newest allowed
versions names the packages that moved. Always exits 0: the suite decides.
"""

from __future__ import annotations

import re
import sys
from importlib import metadata
from pathlib import Path

_PIN = re.compile(r"^([A-Za-z0-9._-]+)==([^\s;\\]+)")


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def main(lock: str) -> int:
    pins = {}
    for line in Path(lock).read_text(encoding="utf-8").splitlines():
        m = _PIN.match(line)
        if m:
            pins[_norm(m[1])] = m[2]
    installed = {_norm(d.metadata["Name"]): d.version for d in metadata.distributions()}
    moved = sorted((k, v, installed[k]) for k, v in pins.items()
                   if k in installed and installed[k] != v)
    print(f"versions that differ from {lock}: {len(moved)}")
    for name, old, new in moved:
        print(f"  {name} {old} (lock) -> {new}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "requirements.lock"))
