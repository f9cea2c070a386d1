"""Controllers by name: the built-in kinds as data, and user classes named
``"package.module:Class"``.

:data:`BUILTIN` is the one table of the built-in kinds. A row names the class (imported
only when a run, or a check of the options, builds one) and says what the simulator needs
to know about the kind without importing it: the safety terms it has (which negative
controls ``--controls`` runs and which failure causes apply), the dynamics it supports, the
optional extra it needs, and the variants ``rectform bench`` times. Adding a built-in is one
row (docs/controllers.md).
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from controllers.composite import CompositeController
from controllers.protocol import Controller

__all__ = ["BUILTIN", "DYNAMICS", "PYTHON", "TERMS", "BenchVariant", "Kind", "kinds",
           "make_controller", "missing_extra", "resolve_target", "row"]

#: The safety terms a kind may have. ``avoidance``, ``obstacle_avoidance`` and
#: ``maintenance`` are the paper's terms (eqs. 5 and 6), switched by the scenario's
#: ``gains:`` of the same names; ``filter``: a safety filter on another kind's accelerations
#: (:attr:`Kind.unfiltered`), which keeps agents and obstacles apart and no link.
TERMS = ("avoidance", "obstacle_avoidance", "maintenance", "filter")
#: The dynamics a kind may support (the double integrator of the simulator's hold model).
DYNAMICS = ("double_integrator",)
#: The kind of a user class (``target``); it has no row: its safety is its own.
PYTHON = "python"


@dataclass(frozen=True)
class BenchVariant:
    """One controller ``rectform bench`` times: its name, the options it is built with,
    whether it is also timed on the compiled law (``<name>_numba``), the largest fleet it is
    timed at (None: any) and the modules it needs (looked up, not imported)."""

    name: str
    options: Mapping[str, Any] = field(default_factory=dict)
    compiled: bool = True
    max_n: int | None = None
    modules: tuple[str, ...] = ()


@dataclass(frozen=True)
class Kind:
    """One built-in kind of controller.

    Attributes
    ----------
    target : str
        Its class, ``"package.module:Class"`` (a subclass of :class:`Controller` that takes
        ``engine``, the formation law's implementation, as a keyword).
    summary : str
        What it is, in a few words (the scenario schema's description of ``kind``).
    terms : frozenset of str
        Its safety terms (:data:`TERMS`).
    unfiltered : str or None
        For a ``filter``: the kind it filters, run instead as its negative control.
    dynamics : tuple of str
        The dynamics it supports (:data:`DYNAMICS`).
    extra : str or None
        The optional extra (``pip install 'rectform[EXTRA]'``) it needs, and ``modules``
        what that extra installs, looked up without importing.
    bench : tuple of BenchVariant
        What ``rectform bench`` times (default: the kind itself, with no options).
    variants : Mapping of str to Mapping
        Named option sets a contender spec may add to the kind (``cbf:braking``: the
        options of ``braking``); docs/comparison.md lists them.
    """

    target: str
    summary: str
    terms: frozenset[str] = frozenset()
    unfiltered: str | None = None
    dynamics: tuple[str, ...] = DYNAMICS
    extra: str | None = None
    modules: tuple[str, ...] = ()
    bench: tuple[BenchVariant, ...] | None = None
    variants: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.terms <= set(TERMS):
            raise ValueError(f"controller row {self.target}: terms {sorted(self.terms)}; "
                             f"allowed: {', '.join(TERMS)}")
        if ("filter" in self.terms) != (self.unfiltered is not None):
            raise ValueError(f"controller row {self.target}: a filter names the kind it "
                             "filters (unfiltered), and only a filter does")
        if not set(self.dynamics) <= set(DYNAMICS):
            raise ValueError(f"controller row {self.target}: dynamics {self.dynamics}; "
                             f"allowed: {', '.join(DYNAMICS)}")
        if bool(self.extra) != bool(self.modules):
            raise ValueError(f"controller row {self.target}: an extra names the modules it "
                             "installs, and modules need an extra")


#: The built-in kinds, in the order the schema lists them.
BUILTIN: dict[str, Kind] = {
    "paper": Kind("controllers.paper:PaperController",
                  "eq. 3/6 (formation, avoidance, maintenance)",
                  frozenset({"avoidance", "obstacle_avoidance", "maintenance"})),
    "cbf": Kind("controllers.cbf:CbfController", "the formation law filtered by a "
                "control-barrier-function QP on the exact rectangles", frozenset({"filter"}),
                unfiltered="nominal",
                bench=(BenchVariant("cbf"),
                       BenchVariant("cbf_central", {"mode": "centralized"}, compiled=False,
                                    max_n=100, modules=("daqp",))),
                # braking plans with |u| <= 2 m/s^2 and |v| <= 1 m/s, and senses far enough
                # for pairs closing at 2 v_max to enter inside its safe set
                variants={"hocbf": {"barrier": "hocbf"},
                          "braking": {"barrier": "braking", "u_max": 2.0, "v_max": 1.0,
                                      "sensing_radius": "auto"},
                          "decentralized": {"mode": "decentralized"},
                          "centralized": {"mode": "centralized"}}),
    "nominal": Kind("controllers.paper:NominalController",
                    "the formation law alone, no safety term"),
    "orca": Kind("controllers.orca:OrcaController", "RVO2's ORCA on each box's enclosing "
                 "disc, tracking the formation law's preferred velocity", frozenset({"filter"}),
                 unfiltered="nominal", extra="orca", modules=("pyrvo",)),
}


def kinds() -> tuple[str, ...]:
    """The kinds a scenario may name: the rows of :data:`BUILTIN`, then ``python``."""
    return (*BUILTIN, PYTHON)


def row(kind: str) -> Kind | None:
    """The row of ``kind``; None for ``python`` (a user class).

    Raises
    ------
    ValueError
        A kind that is neither.
    """
    if kind == PYTHON:
        return None
    if kind not in BUILTIN:
        raise ValueError(f"controller kind {kind!r}: allowed {', '.join(kinds())}")
    return BUILTIN[kind]


def missing_extra(kind: str) -> str | None:
    """What to install for ``kind`` when a module its extra brings is absent, else None."""
    r = row(kind)
    if r is None or r.extra is None:
        return None
    absent = [m for m in r.modules if importlib.util.find_spec(m) is None]
    if not absent:
        return None
    return (f"kind {kind} needs the optional extra '{r.extra}' ({', '.join(absent)} is not "
            f"installed): pip install 'rectform[{r.extra}]'")


def resolve_target(target: str) -> type[Controller]:
    """The class named by ``"package.module:Class"`` (a subclass of :class:`Controller`)."""
    module, sep, name = target.partition(":")
    if not (sep and module and name):
        raise ValueError(f"controller target {target!r}: expected 'package.module:Class'")
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        raise ValueError(f"controller target {target!r}: cannot import {module!r} "
                         f"({exc})") from exc
    cls = getattr(mod, name, None)
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise ValueError(f"controller target {target!r}: {module}.{name} is not a subclass "
                         "of controllers.protocol.Controller")
    return cls


def make_controller(kind: str = "paper", target: str | None = None,
                    options: Mapping[str, Any] | None = None, *,
                    engine: type[CompositeController] | None = None) -> Controller:
    """A controller of ``kind`` (:func:`kinds`), built with ``options`` as keywords.

    ``target`` names the class for ``kind="python"`` and must be absent otherwise.
    ``engine`` (built-ins only) is the implementation of the formation law they use
    (default the numpy reference, ``controllers.composite.CompositeController``).

    Raises
    ------
    ValueError
        Unknown kind, a kind whose optional extra is not installed, a target that does not
        fit the kind, an option the class rejects (``TypeError`` from its constructor is
        reported as ``ValueError`` naming it).
    """
    r = row(kind)
    if r is None:
        if not target:
            raise ValueError("controller kind 'python' needs target: 'package.module:Class'")
        cls = resolve_target(target)
    elif target is not None:
        raise ValueError(f"controller target {target!r} is only for kind 'python', "
                         f"not {kind!r}")
    else:
        missing = missing_extra(kind)
        if missing:
            raise ValueError(f"controller {missing}")
        cls = resolve_target(r.target)
    opts = dict(options or {})
    if "engine" in opts:
        raise ValueError("controller option 'engine' is not a scenario option")
    kwargs = {} if engine is None or r is None else {"engine": engine}
    try:
        return cls(**opts, **kwargs)
    except TypeError as exc:
        raise ValueError(f"controller {kind} ({cls.__name__}) options {sorted(opts)}: "
                         f"{exc}") from exc
