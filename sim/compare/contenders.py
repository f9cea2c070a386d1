"""Which controllers a comparison runs: the ``--controllers`` list, parsed and checked.

Each item is a built-in name (``paper``, ``cbf``, ``orca``, ``nominal``: default options),
optionally followed by ``:``-separated words, each a named variant of the kind
(:attr:`controllers.registry.Kind.variants`, e.g. ``cbf:braking:centralized``) or an option
``key=value`` (a YAML scalar: ``cbf:braking:u_max=3``), applied left to right; a user class
``package.module:Class`` (kind ``python``, the class's default options); or ``scenario``:
the scenario file's own ``controller:`` block, options and all.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import yaml

from controllers.registry import BUILTIN, PYTHON, make_controller
from sim.compare.errors import CompareError
from sim.scenario import Scenario

__all__ = ["ALLOWED", "SCENARIO", "Contender", "parse_controllers"]

#: The item naming the scenario file's own ``controller:`` block.
SCENARIO = "scenario"
#: What ``--controllers`` accepts, as error messages say it.
ALLOWED = (f"{', '.join(BUILTIN)} (each optionally followed by :VARIANT or :key=value "
           f"words), {SCENARIO} or package.module:Class")


@dataclass(frozen=True)
class Contender:
    """One controller of a comparison.

    Attributes
    ----------
    label : str
        Its name in the table, compare.json, the plot's legend and the video pane's title.
    kind, target, options
        The scenario ``controller:`` block it runs under (``target`` for ``python`` only).
    """

    label: str
    kind: str
    target: str | None = None
    options: Mapping[str, Any] = field(default_factory=dict)

    @property
    def title(self) -> str:
        """The label with the options, when there are some (the video pane's title)."""
        if not self.options:
            return self.label
        opts = ", ".join(f"{k}={v}" for k, v in self.options.items())
        return f"{self.label} ({opts})"

    def block(self) -> dict[str, Any]:
        """The ``controller:`` block, as compare.json records it."""
        return {"kind": self.kind, "target": self.target, "options": dict(self.options)}


def _variants(kind: str) -> str:
    names = sorted(BUILTIN[kind].variants)
    return (f"its variants: {', '.join(names)}" if names else "it has no variants") + \
        ", or an option as key=value"


def _builtin(spec: str) -> Contender:
    """A built-in kind with its variants and options, ``KIND[:WORD]...``."""
    kind, *words = spec.split(":")
    options: dict[str, Any] = {}
    set_by: dict[str, str] = {}
    for word in words:
        key, eq, value = word.partition("=")
        if eq:
            if not key.isidentifier():
                raise CompareError(f"--controllers: {spec}: option {word!r}: expected "
                                   "key=value with key an option name")
            try:
                options[key] = yaml.safe_load(value) if value else None
            except yaml.YAMLError:
                raise CompareError(f"--controllers: {spec}: option {word!r}: the value is "
                                   "not a YAML scalar") from None
            set_by[key] = word
            continue
        variant = BUILTIN[kind].variants.get(word)
        if variant is None:
            raise CompareError(f"--controllers: {spec}: {kind} has no variant {word!r}; "
                               f"{_variants(kind)}")
        for key, value in variant.items():
            if key in options and options[key] != value and set_by[key] != word:
                raise CompareError(f"--controllers: {spec}: {set_by[key]} and {word} set "
                                   f"{key} differently; give one")
            options[key], set_by[key] = value, word
    return Contender(spec, kind, None, options)


def _one(name: str, scenario: Scenario) -> Contender:
    if name.partition(":")[0] in BUILTIN:
        return _builtin(name)
    if name == SCENARIO:
        spec = scenario.controller
        return Contender(SCENARIO, spec.kind, spec.target, dict(spec.options or {}))
    if ":" in name:
        return Contender(name.rpartition(":")[2], PYTHON, name)
    raise CompareError(f"--controllers: got {name!r}; allowed: {ALLOWED}")


def parse_controllers(text: str, scenario: Scenario) -> list[Contender]:
    """The contenders of ``--controllers`` ``text`` (comma-separated), each checked.

    Parameters
    ----------
    text : str
        E.g. ``"paper,cbf,nominal"``.
    scenario : Scenario
        The scenario compared (its ``controller:`` block stands for ``scenario``).

    Raises
    ------
    CompareError
        An empty or unknown item, two items with the same label, a class that cannot be
        imported or is no controller, options the controller refuses.
    """
    names = [x.strip() for x in str(text).split(",")]
    if not any(names) or not all(names):
        raise CompareError(f"--controllers: got {text!r}; allowed: a comma-separated list "
                           f"of {ALLOWED}")
    out = [_one(name, scenario) for name in names]
    labels = [c.label for c in out]
    twice = sorted({x for x in labels if labels.count(x) > 1})
    if twice:
        raise CompareError(f"--controllers: {', '.join(twice)} listed twice; each "
                           "controller once")
    for c in out:
        try:
            make_controller(c.kind, c.target, c.options)
        except ValueError as exc:
            raise CompareError(f"--controllers: {c.label}: {exc}") from None
    return out
