"""Problems of a scenario: :class:`Issue`, :class:`ScenarioError`, :class:`ScenarioWarning`.

Every problem reads ``file:line: field.path: got VALUE; allowed: WHAT``. :class:`Where`
turns a field path into an :class:`Issue` with the YAML line of that field (or of its
nearest enclosing block), and :func:`fmt` shows values the way YAML would.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from pydantic import BaseModel
from pydantic_core import PydanticCustomError

__all__ = ["INAPPLICABLE", "FieldPath", "Issue", "ScenarioError", "ScenarioWarning", "Where",
           "agent_index", "dotted", "fail", "fmt", "g", "metres", "more", "named", "ordered"]

#: The code of an issue saying the controller cannot run from this start
#: (:class:`controllers.protocol.Inapplicable`), and the status of such a run's row.
INAPPLICABLE = "inapplicable"
#: A field path: keys and list indices (``("agents", 3, "pose")``).
FieldPath = tuple[str | int, ...]


@dataclass(frozen=True)
class Issue:
    """One problem of a scenario: where it is, which field, what is wrong and allowed.

    Attributes
    ----------
    source : str
        File name (or the label given to :func:`~sim.scenario.loads`).
    line : int or None
        1-based YAML line, when it can be known.
    path : str
        Dotted field path, list items as ``[k]`` (``agents[3].pose``); empty for the file.
    message : str
        ``got VALUE; allowed: WHAT`` or a sentence naming the value and what is allowed.
    code : str
        Kind of problem (``"schema"``, ``"yaml"``, ``"overlap"``, ``"gains"``, ...).
    """

    source: str
    line: int | None
    path: str
    message: str
    code: str = "schema"

    def __str__(self) -> str:
        where = self.source if self.line is None else f"{self.source}:{self.line}"
        return f"{where}: {self.path}: {self.message}" if self.path else f"{where}: {self.message}"


class ScenarioError(ValueError):
    """An invalid scenario; ``str`` has one line per problem (see :class:`Issue`).

    Parameters
    ----------
    issues : Issue, str or sequence of them
        The problems; ``issues`` keeps them as a tuple of :class:`Issue`.
    """

    def __init__(self, issues: Issue | str | Sequence[Issue | str]) -> None:
        if isinstance(issues, Issue | str):
            issues = [issues]
        self.issues: tuple[Issue, ...] = ordered(
            i if isinstance(i, Issue) else Issue("<scenario>", None, "", str(i), "other")
            for i in issues
        )
        super().__init__("\n".join(dict.fromkeys(str(i) for i in self.issues)))

    def __reduce__(self) -> tuple[type[ScenarioError], tuple[tuple[Issue, ...]]]:
        return type(self), (self.issues,)


def ordered(issues: Iterable[Issue]) -> tuple[Issue, ...]:
    """The issues in line order (stable: those of one line keep their order; those without
    a line come last), so a file's problems read top to bottom."""
    return tuple(sorted(issues, key=lambda i: math.inf if i.line is None else i.line))


class ScenarioWarning(UserWarning):
    """A valid scenario whose parameters do not give the guarantees of docs/paper.md §4."""


def fmt(v: Any, limit: int = 80) -> str:
    """Format a value the way YAML would show it (``null``, ``true``, ``[1, 2]``)."""

    def rec(x: Any) -> str:
        if x is None:
            return "null"
        if isinstance(x, bool | np.bool_):
            return "true" if x else "false"
        if isinstance(x, int | np.integer):
            return str(int(x))
        if isinstance(x, float | np.floating):
            return repr(float(x))
        if isinstance(x, str):
            return repr(x)
        if isinstance(x, dict):
            return "{" + ", ".join(f"{rec(k)}: {rec(w)}" for k, w in x.items()) + "}"
        if isinstance(x, list | tuple):
            return "[" + ", ".join(rec(w) for w in x) + "]"
        if isinstance(x, BaseModel):
            return rec(x.model_dump())
        return repr(x)

    try:
        text = rec(v)
    except RecursionError:
        text = "<recursive value>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def g(x: float) -> str:
    """A bound or a measured value, 6 significant digits."""
    return f"{x:.6g}"


def metres(x: float) -> str:
    """A length or distance with its unit (:func:`g` digits): ``-0.6 m``."""
    return f"{g(x)} m"


def named(kind: str, index: int, names: Sequence[str]) -> str:
    """An agent or obstacle as a message names it: ``agents[2] (cart3)`` when it has a name
    of its own, ``agents[2]`` when its name is the default (``a2``, ``o2``)."""
    default = f"{kind[0]}{index}"
    name = names[index] if 0 <= index < len(names) else default
    return f"{kind}[{index}]" if name == default else f"{kind}[{index}] ({name})"


def dotted(path: Sequence[str | int]) -> str:
    """``("agents", 3, "pose")`` -> ``"agents[3].pose"``."""
    out = ""
    for el in path:
        out += f"[{el}]" if isinstance(el, int) else (f".{el}" if out else str(el))
    return out


@dataclass(frozen=True)
class Where:
    """Source label and YAML line map of a scenario: turns a field path into an Issue."""

    source: str
    lines: dict[FieldPath, int]

    def line(self, path: Sequence[str | int]) -> int | None:
        """The line of ``path``, or of its nearest enclosing block with a known line."""
        path = tuple(path)
        while True:
            if path in self.lines:
                return self.lines[path]
            if not path:
                return None
            path = path[:-1]

    def issue(self, path: Sequence[str | int], message: str, code: str = "check") -> Issue:
        """The Issue of ``message`` about the field ``path``."""
        return Issue(self.source, self.line(path), dotted(path), message, code)

    def error(self, path: Sequence[str | int], message: str, code: str = "check") -> ScenarioError:
        """The ScenarioError of one Issue (see :meth:`issue`)."""
        return ScenarioError(self.issue(path, message, code))


def agent_index(ref: int | str, names: Sequence[str], at: Where, path: Sequence[str | int],
                code: str) -> int:
    """The index of the agent ``ref`` names (an index, or a name: its ``name:``, or ``aK``
    for an agent without one), or the error naming the field ``path``."""
    if isinstance(ref, str):
        if ref not in names:
            near = difflib.get_close_matches(ref, list(names), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise at.error(path, f"got {ref!r}{hint}; allowed: an agent name of this "
                           "scenario", code)
        return list(names).index(ref)
    if ref >= len(names):
        raise at.error(path, f"got {ref}; allowed: an agent index 0..{len(names) - 1} or "
                       "an agent's name", code)
    return ref


def fail(at: FieldPath, got: Any, allowed: str) -> PydanticCustomError:
    """The error a model validator raises about its sub-field ``at``: the one template that
    :mod:`sim.scenario.validation` turns into ``got VALUE; allowed: WHAT``."""
    return PydanticCustomError("rectform", "{allowed}", {"at": at, "got": got, "allowed": allowed})


def more(at: Where, path: Sequence[str | int], listed: Sequence[Issue], extra: int, what: str,
         code: str) -> Issue:
    """``... and N more WHAT`` after the ``listed`` cases of a cut list, on their last line
    (in line order it follows them)."""
    lines = [i.line for i in listed if i.line is not None]
    return replace(at.issue(path, f"... and {extra} more {what}", code),
                   line=max(lines) if lines else None)
