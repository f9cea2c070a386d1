"""Who a benchmark scores: the ``--controllers`` list, parsed and checked before any run.

An item is a built-in kind (``paper``, ``cbf``, ``nominal``, ``orca``), a user controller
class ``package.module:Class`` (a ``python`` plug-in, as in a scenario's ``controller:``
block), or ``policy:package.module:function``: a PettingZoo policy, a callable from one
agent's observation of :mod:`sim.env` to its action, run through ``sim.env.parallel_env``.
A plug-in is recorded by its module's SHA-256, so a leaderboard names the code it scored.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from controllers.registry import BUILTIN, PYTHON, make_controller
from sim.compare.contenders import Contender
from sim.core.errors import RectformError

__all__ = ["ALLOWED", "POLICY", "BenchmarkError", "Entrant", "module_sha256", "parse",
           "resolve_policy"]

#: The prefix of a PettingZoo policy item.
POLICY = "policy:"
#: What ``--controllers`` accepts, as error messages say it.
ALLOWED = (f"{', '.join(BUILTIN)}, package.module:Class or "
           f"{POLICY}package.module:function")


class BenchmarkError(RectformError, ValueError):
    """Invalid benchmark input (suite, selection, controllers, folders); nothing was run."""


@dataclass(frozen=True)
class Entrant(Contender):
    """One controller of a benchmark: a comparison's contender, or a policy.

    Attributes
    ----------
    policy : str or None
        ``package.module:function`` of a PettingZoo policy (the scenario's own controller
        then only broadcasts its messages, as in :mod:`sim.env`).
    module_sha256 : str or None
        The SHA-256 of a plug-in's module file (None for a built-in).
    """

    policy: str | None = None
    module_sha256: str | None = None

    def record(self) -> dict[str, Any]:
        """What ``leaderboard.json`` records of it."""
        return {**self.block(), "policy": self.policy, "module_sha256": self.module_sha256}

    @classmethod
    def from_record(cls, label: str, rec: Mapping[str, Any]) -> Entrant:
        """The entrant a leaderboard recorded (:meth:`record`) under ``label``."""
        return cls(label, str(rec["kind"]), rec.get("target"), dict(rec.get("options") or {}),
                   policy=rec.get("policy"), module_sha256=rec.get("module_sha256"))

    def document(self, document: Mapping[str, Any]) -> dict[str, Any]:
        """An episode's scenario document under this controller (what ``--export`` writes;
        a policy's is the episode's own, whose controller only broadcasts)."""
        if self.policy is not None:
            return dict(document)
        block: dict[str, Any] = {"kind": self.kind}
        if self.target is not None:
            block["target"] = self.target
        if self.options:
            block["options"] = dict(self.options)
        return {**document, "controller": block}


def module_sha256(target: str) -> str:
    """The SHA-256 of the file of ``package.module`` in ``"package.module:name"``."""
    module = target.partition(":")[0]
    try:
        spec = importlib.util.find_spec(module)
    except (ImportError, ValueError) as exc:
        raise BenchmarkError(f"--controllers: cannot find module {module!r} ({exc})") from None
    if spec is None or spec.origin is None or not Path(spec.origin).is_file():
        raise BenchmarkError(f"--controllers: cannot find module {module!r}; allowed: an "
                             "importable module (on PYTHONPATH)")
    return hashlib.sha256(Path(spec.origin).read_bytes()).hexdigest()


def resolve_policy(target: str) -> Callable[[Any], Any]:
    """The callable named by ``"package.module:function"``."""
    module, sep, name = target.partition(":")
    if not (sep and module and name):
        raise ValueError(f"policy {target!r}: expected 'package.module:function'")
    try:
        fn = getattr(importlib.import_module(module), name, None)
    except ImportError as exc:
        raise ValueError(f"policy {target!r}: cannot import {module!r} ({exc})") from None
    if not callable(fn):
        raise ValueError(f"policy {target!r}: {module}.{name} is not callable")
    return fn


def _one(name: str) -> Entrant:
    if name in BUILTIN:
        try:
            make_controller(name)
        except ValueError as exc:  # an optional extra missing (orca)
            raise BenchmarkError(f"--controllers: {name}: {exc}") from None
        return Entrant(name, name)
    if name.startswith(POLICY):
        target = name[len(POLICY):]
        try:
            resolve_policy(target)
        except ValueError as exc:
            raise BenchmarkError(f"--controllers: {exc}") from None
        return Entrant(name, "paper", policy=target, module_sha256=module_sha256(target))
    if ":" in name:
        try:
            make_controller(PYTHON, name)
        except ValueError as exc:
            raise BenchmarkError(f"--controllers: {exc}") from None
        return Entrant(name, PYTHON, name, module_sha256=module_sha256(name))
    raise BenchmarkError(f"--controllers: unknown controller {name!r}; allowed: {ALLOWED}")


def parse(text: str) -> list[Entrant]:
    """The entrants of ``--controllers`` ``text`` (comma-separated), each checked.

    Raises
    ------
    BenchmarkError
        An empty or unknown item, one listed twice, a class or policy that cannot be
        imported, an optional extra that is not installed.
    """
    names = [x.strip() for x in str(text).split(",")]
    if not all(names):
        raise BenchmarkError(f"--controllers: got {text!r}; allowed: a comma-separated list "
                             f"of {ALLOWED}")
    twice = sorted({x for x in names if names.count(x) > 1})
    if twice:
        raise BenchmarkError(f"--controllers: {', '.join(twice)} listed twice; each "
                             "controller once")
    return [_one(n) for n in names]
