"""YAML text to Python data, with the line of every key and list item.

Duplicate keys are errors (PyYAML would keep the last one silently); every problem is a
:class:`~sim.scenario.errors.ScenarioError` with the file and, where known, the line.
"""

from __future__ import annotations

from typing import Any

import yaml

from sim.scenario.errors import FieldPath, Issue, ScenarioError, dotted

__all__ = ["parse"]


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
        Syntax errors and duplicate keys.
    """
    loader = yaml.SafeLoader(text)
    dupes: list[tuple[FieldPath, int, int]] = []
    data: Any = None
    try:
        node = loader.get_single_node()
        if node is None:
            return None, {}
        lines: dict[FieldPath, int] = {(): node.start_mark.line + 1}
        _index_nodes(node, (), lines, set(), dupes)
        if not dupes:
            data = loader.construct_document(node)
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
    finally:
        loader.dispose()
    if dupes:
        raise ScenarioError([
            Issue(source, line, dotted(path), f"duplicate key {path[-1]!r} (first at line "
                  f"{first}); allowed: each key once", "yaml")
            for path, line, first in dupes
        ])
    return data, lines
