"""Controllers by name: the built-ins and user classes named ``"package.module:Class"``."""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any

from controllers.composite import CompositeController
from controllers.protocol import Controller

__all__ = ["BUILTIN", "KINDS", "make_controller", "resolve_target"]

#: The built-in kinds and their classes, imported when asked for (the CBF filter's QPs
#: would slow down every ``rectform validate``).
BUILTIN: dict[str, str] = {
    "paper": "controllers.paper:PaperController",
    "cbf": "controllers.cbf:CbfController",
    "nominal": "controllers.paper:NominalController",
}
KINDS = (*BUILTIN, "python")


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
    """A controller of ``kind`` (:data:`KINDS`), built with ``options`` as keywords.

    ``target`` names the class for ``kind="python"`` and must be absent otherwise.
    ``engine`` (built-ins only) is the implementation of the formation law they use
    (default the numpy reference, ``controllers.composite.CompositeController``).

    Raises
    ------
    ValueError
        Unknown kind, a target that does not fit the kind, an option the class rejects
        (``TypeError`` from its constructor is reported as ``ValueError`` naming it).
    """
    if kind not in KINDS:
        raise ValueError(f"controller kind {kind!r}: allowed {', '.join(KINDS)}")
    if kind == "python":
        if not target:
            raise ValueError("controller kind 'python' needs target: 'package.module:Class'")
        cls = resolve_target(target)
    elif target is not None:
        raise ValueError(f"controller target {target!r} is only for kind 'python', "
                         f"not {kind!r}")
    else:
        cls = resolve_target(BUILTIN[kind])
    opts = dict(options or {})
    if "engine" in opts:
        raise ValueError("controller option 'engine' is not a scenario option")
    kwargs = {} if engine is None or kind == "python" else {"engine": engine}
    try:
        return cls(**opts, **kwargs)
    except TypeError as exc:
        raise ValueError(f"controller {kind} ({cls.__name__}) options {sorted(opts)}: "
                         f"{exc}") from exc
