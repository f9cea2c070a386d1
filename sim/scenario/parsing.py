"""YAML text to Python data, with the line of every key and list item, and bounded cost.

A scenario comes from anyone, so parsing refuses what would make it slow or crash before
validation sees it: files over :data:`MAX_BYTES`, nesting deeper than :data:`MAX_DEPTH`,
documents that expand to more than :data:`MAX_NODES` nodes once their aliases are counted
at every use (the "billion laughs"), aliases inside their own anchor (a recursive
document), control characters and duplicate keys. Each is a
:class:`~sim.scenario.errors.ScenarioError` naming the problem and the limit. Numbers are
read as YAML 1.2 writes them (``1e9`` and ``1.0e-3`` are floats).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from sim.scenario.errors import FieldPath, Issue, ScenarioError, dotted

__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_NODES", "check_size", "parse", "read_text"]

#: Largest scenario file (or text) read, in bytes.
MAX_BYTES = 1 << 20
#: Most YAML nodes of a document, every alias counted as a copy of the node it refers to.
MAX_NODES = 100_000
#: Deepest nesting of YAML collections.
MAX_DEPTH = 64

_TOO_DEEP = (f"got collections nested more than {MAX_DEPTH} levels deep; allowed: at most "
             f"{MAX_DEPTH} levels")
_TOO_BIG = (f"got more than {MAX_BYTES} bytes; allowed: a scenario of at most {MAX_BYTES} "
            "bytes (1 MiB)")


class _Refused(Exception):
    """A document the bounded composer will not build: the message and where."""

    def __init__(self, message: str, mark: yaml.Mark | None) -> None:
        super().__init__(message)
        self.message, self.mark = message, mark


class _BoundedLoader(yaml.SafeLoader):
    """PyYAML's safe loader whose composer counts what it builds.

    A node's size is 1 + the sizes of its children, an alias contributing the size of the
    node it refers to; the running total of the sizes of the nodes built and of the aliases
    used is the size of the expanded document, so the count stops a document as soon as it
    passes the budget, while the node graph itself stays as small as the text.
    """

    def __init__(self, text: str) -> None:
        super().__init__(text)
        self._sizes: dict[int, int] = {}  # by id(): the nodes live as long as the loader
        self._total = 0
        self._depth = 0

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            node = self.anchors.get(event.anchor)
            if node is not None:
                if id(node) not in self._sizes:
                    raise _Refused(f"got the alias *{event.anchor} inside its own anchor "
                                   f"&{event.anchor} (a recursive document); allowed: an "
                                   "alias of a node that is complete where the alias appears",
                                   event.start_mark)
                self._count(self._sizes[id(node)], event.start_mark, event.anchor)
            return super().compose_node(parent, index)  # (an undefined alias: PyYAML's error)
        event = self.peek_event()
        if self._depth >= MAX_DEPTH:
            raise _Refused(_TOO_DEEP, event.start_mark)
        self._count(1, event.start_mark, None)
        self._depth += 1
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        children = [c for kv in node.value for c in kv] if isinstance(node, yaml.MappingNode) \
            else node.value if isinstance(node, yaml.SequenceNode) else []
        self._sizes[id(node)] = 1 + sum(self._sizes[id(c)] for c in children)
        return node

    def fetch_flow_collection_start(self, TokenClass: type[yaml.Token]) -> None:
        # the scanner looks ahead past every "[" of a line: stop it before the composer would
        if self.flow_level >= MAX_DEPTH:
            raise _Refused(_TOO_DEEP, self.get_mark())
        super().fetch_flow_collection_start(TokenClass)

    def _count(self, size: int, mark: yaml.Mark, alias: str | None) -> None:
        self._total += size
        if self._total > MAX_NODES:
            why = f" (here *{alias} expands to {size} nodes)" if alias is not None else ""
            raise _Refused(f"got a document of more than {MAX_NODES} YAML nodes once its "
                           f"aliases are expanded{why}; allowed: at most {MAX_NODES} nodes, "
                           "an alias counting as a copy of what it refers to", mark)


# YAML 1.2's floats: PyYAML reads YAML 1.1, where an exponent needs a sign and a point,
# so ``1e9`` and ``1.0e9`` would be text that no number field takes.
_BoundedLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def _index_nodes(node: yaml.Node, path: FieldPath, lines: dict[FieldPath, int],
                 seen: set[int], dupes: list[tuple[FieldPath, int, int]]) -> None:
    if id(node) in seen:
        return
    seen.add(id(node))
    if isinstance(node, yaml.MappingNode):
        first: dict[str, int] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                continue
            key, line = key_node.value, key_node.start_mark.line + 1
            if key in first and key != "<<":
                dupes.append(((*path, key), line, first[key]))
            first.setdefault(key, line)
            lines.setdefault((*path, key), line)
            _index_nodes(value_node, (*path, key), lines, seen, dupes)
    elif isinstance(node, yaml.SequenceNode):
        for k, item in enumerate(node.value):
            lines.setdefault((*path, k), item.start_mark.line + 1)
            _index_nodes(item, (*path, k), lines, seen, dupes)


def _compose(text: str) -> tuple[Any, dict[FieldPath, int], list[tuple[FieldPath, int, int]]]:
    """The data, the line map and the duplicate keys of one YAML document."""
    loader = _BoundedLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None, {}, []
        lines: dict[FieldPath, int] = {(): node.start_mark.line + 1}
        dupes: list[tuple[FieldPath, int, int]] = []
        _index_nodes(node, (), lines, set(), dupes)
        return (None if dupes else loader.construct_document(node)), lines, dupes
    finally:
        loader.dispose()


def parse(text: str, source: str) -> tuple[Any, dict[FieldPath, int]]:
    """Parse one YAML document and map every key and list item to its 1-based line.

    Parameters
    ----------
    text : str
        The YAML document.
    source : str
        Label used in error messages.

    Returns
    -------
    data : Any
        The document (None when it is empty).
    lines : dict
        Field path (``("agents", 0, "pose")``) -> line.

    Raises
    ------
    ScenarioError
        Syntax errors, duplicate keys and every refused document (see the module).
    """
    check_size(text, source)
    try:
        data, lines, dupes = _compose(text)
    except _Refused as e:
        raise ScenarioError(Issue(source, e.mark.line + 1 if e.mark else None, "", e.message,
                                  "yaml")) from None
    except yaml.reader.ReaderError as e:
        line = text.count("\n", 0, e.position) + 1
        raise ScenarioError(Issue(source, line, "", f"got the control character "
                                  f"#x{e.character:04x}; allowed: printable text (YAML "
                                  "forbids control characters)", "yaml")) from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        what = " ".join(x for x in (e.context, e.problem) if x)
        raise ScenarioError(Issue(source, mark.line + 1 if mark else None, "",
                                  f"YAML syntax error: {what}", "yaml")) from None
    except yaml.YAMLError as e:
        raise ScenarioError(Issue(source, None, "", f"YAML error: {e}", "yaml")) from None
    except (ValueError, TypeError, OverflowError, RecursionError) as e:
        raise ScenarioError(Issue(source, None, "", f"YAML value cannot be read: {e}",
                                  "yaml")) from None
    if dupes:
        raise ScenarioError([
            Issue(source, line, dotted(path), f"duplicate key {path[-1]!r} (first at line "
                  f"{first}); allowed: each key once", "yaml")
            for path, line, first in dupes
        ])
    return data, lines


def check_size(text: str, source: str) -> None:
    """Refuse a text of more than :data:`MAX_BYTES` bytes (UTF-8)."""
    if len(text) > MAX_BYTES or len(text.encode("utf-8", "surrogatepass")) > MAX_BYTES:
        raise ScenarioError(Issue(source, None, "", _TOO_BIG, "file"))


def read_text(path: Path) -> str:
    """The text of a scenario file, refused unread past :data:`MAX_BYTES`.

    Decoded as UTF-8 with universal newlines, like ``Path.read_text``.

    Raises
    ------
    ScenarioError
        Unreadable, too large, or not UTF-8.
    """
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_BYTES + 1)
        if len(raw) > MAX_BYTES:
            raise ScenarioError(Issue(str(path), None, "", _TOO_BIG, "file"))
        text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(Issue(str(path), None, "", f"cannot read the file: {e}",
                                  "file")) from None
    return text.replace("\r\n", "\n").replace("\r", "\n") if "\r" in text else text

