"""The README's scenario field reference, generated from the JSON Schema.

``python -m sim.scenario.schema_doc`` rewrites the block between the markers in README.md;
``tests/test_readme.py`` checks that the README is up to date.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from sim.scenario.model import json_schema

BEGIN, END = "<!-- schema:begin -->", "<!-- schema:end -->"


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


def update(readme: Path) -> None:
    """Rewrite the block between the markers of ``readme`` with :func:`markdown`."""
    text = readme.read_text()
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    readme.write_text(f"{head}{BEGIN}\n{markdown()}{END}{tail}")


if __name__ == "__main__":
    update(Path(sys.argv[1] if len(sys.argv) > 1 else "README.md"))
