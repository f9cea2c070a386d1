"""The scenario field reference of docs/scenarios.md, generated from the JSON Schema.

``python -m tools.schema_doc [FILE]`` rewrites the block between the markers in
FILE (default: the repository's docs/scenarios.md), atomically;
``tests/tools/test_schema_doc.py`` checks that the file is current.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from sim.scenario.model import json_schema
from tools.doc_block import generated_block, replace_generated

__all__ = ["BEGIN", "DOC", "END", "block", "markdown", "update"]

BEGIN, END = "<!-- schema:begin -->", "<!-- schema:end -->"
#: The document that holds the field reference.
DOC = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"


def _type(p: dict[str, Any]) -> str:
    if "$ref" in p:
        return str(p["$ref"]).split("/")[-1]
    for key in ("anyOf", "oneOf"):
        if key in p:
            return " or ".join(_type(x) for x in p[key])
    if "const" in p:
        return repr(p["const"])
    if "enum" in p:
        return " or ".join(map(repr, p["enum"]))
    if p.get("type") == "array" and "prefixItems" in p:
        return "[" + ", ".join(_type(x) for x in p["prefixItems"]) + "]"
    if p.get("type") == "array" and "items" in p:
        return f"list[{_type(p['items'])}]"
    return str(p.get("type", ""))


def _table(title: str, d: dict[str, Any]) -> list[str]:
    req = set(d.get("required", []))
    out = [f"#### `{title}`", "", "| field | type | default | meaning |", "|---|---|---|---|"]
    for name, p in d.get("properties", {}).items():
        default = "required" if name in req else json.dumps(p["default"]) if "default" in p else ""
        cells = (_type(p), default, p.get("description") or "")
        out.append(f"| `{name}` | " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return [*out, ""]


def markdown() -> str:
    """The field reference: one table for the top level, one per block."""
    schema = json_schema()
    lines = _table("top level", schema)
    for name, d in schema.get("$defs", {}).items():
        if "properties" in d:
            lines += _table(name, d)
    return "\n".join(lines).strip() + "\n"


def block(text: str) -> str:
    """The generated part of ``text``: what lies between the markers."""
    return generated_block(text, BEGIN, END)


def update(doc: Path = DOC) -> None:
    """Rewrite the block between the markers of ``doc`` with :func:`markdown`."""
    replace_generated(doc, BEGIN, END, markdown())


if __name__ == "__main__":
    update(Path(sys.argv[1]) if len(sys.argv) > 1 else DOC)
