"""The locked install of the documented CI snippet: the README's and docs/ci.md's workflow
install requirements.lock (by hash) and then rectform without resolving again, the lock
pins everything rectform and its ``ci`` extra need, and ``make lock`` and ``make``'s
EXTRAS cover every extra of pyproject.toml."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest
import yaml
from packaging.markers import default_environment
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

LOCKED = "pip install --require-hashes -r rectform/requirements.lock"
SELF = "pip install --no-deps --no-build-isolation ./rectform"


def _pins(lock: str, python: str) -> dict[str, str]:
    """Package -> pinned version, for the lines of ``lock`` whose marker holds on
    ``python``."""
    env = dict(default_environment(), python_version=python, python_full_version=f"{python}.0",
               sys_platform="linux", platform_system="Linux")
    out = {}
    for line in lock.splitlines():
        if line.startswith((" ", "#")) or "==" not in line:
            continue
        req = Requirement(line.rstrip(" \\"))
        if req.marker is None or req.marker.evaluate(env):
            out[canonicalize_name(req.name)] = next(iter(req.specifier)).version
    return out


def unpinned(requirements: list[str], pins: dict[str, str]) -> list[str]:
    """The requirements the pins do not meet (missing, or a version outside the range)."""
    bad = []
    for text in requirements:
        req = Requirement(text)
        version = pins.get(canonicalize_name(req.name))
        if version is None or not req.specifier.contains(version, prereleases=True):
            bad.append(text)
    return bad


@pytest.fixture(scope="module")
def project(root: Path) -> dict:
    return tomllib.loads((root / "pyproject.toml").read_text())


@pytest.mark.parametrize("doc", ["README.md", "docs/ci.md"])
def test_the_snippet_installs_the_lock_then_rectform_without_resolving(root: Path, doc: str):
    block = re.search(r"```yaml\n(.*?)```", (root / doc).read_text(), re.DOTALL)
    assert block
    runs = [s["run"].split("#")[0].strip() for s in yaml.safe_load(block.group(1)) if "run" in s]
    assert runs[:2] == [LOCKED, SELF]
    assert "pip install ./rectform" not in runs  # the unpinned install is gone


@pytest.mark.parametrize("python", ["3.11", "3.12"])
def test_the_lock_pins_what_rectform_and_its_ci_extra_need(root: Path, project: dict,
                                                            python: str):
    pins = _pins((root / "requirements.lock").read_text(), python)
    extras = project["project"]["optional-dependencies"]
    assert {canonicalize_name(Requirement(r).name) for r in extras["ci"]} == {
        "pytest", "pytest-xdist"}
    needed = (project["project"]["dependencies"] + extras["ci"]
              + project["build-system"]["requires"])
    assert unpinned(needed, pins) == []
    # negative controls: a package the lock lacks, a range its pin is outside
    assert unpinned(["no-such-package>=1", "pytest>=999"], pins) == [
        "no-such-package>=1", "pytest>=999"]


def test_make_installs_and_locks_every_extra(root: Path, project: dict):
    makefile = (root / "Makefile").read_text()
    extras = set(project["project"]["optional-dependencies"])
    (listed,) = re.findall(r"^EXTRAS\s*:=\s*(\S+)", makefile, re.MULTILINE)
    assert set(listed.split(",")) == extras
    lock = makefile.split("\nlock:")[1].split("\n\n")[0]
    compiles = lock.split("uv pip compile")[1:]
    assert len(compiles) == 2
    for command in compiles:
        assert set(re.findall(r"--extra (\S+)", command)) == extras
