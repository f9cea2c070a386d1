"""docs/scenarios.md holds the field reference of every scenario field, kept current."""

from __future__ import annotations

import pytest

from sim.scenario import json_schema
from tools.schema_doc import BEGIN, DOC, END, block, markdown, update


def test_field_reference_is_current():
    assert block(DOC.read_text()).strip() == markdown().strip(), \
        "run: python -m tools.schema_doc"


def test_every_block_and_field_has_a_row():
    text = markdown()
    schema = json_schema()
    for name, d in [("top level", schema), *schema["$defs"].items()]:
        if "properties" in d:
            assert f"#### `{name}`" in text, name
            for field in d["properties"]:
                assert f"| `{field}` |" in text, (name, field)


def test_update_rewrites_only_the_block(tmp_path):
    doc = tmp_path / "doc.md"
    doc.write_text(f"# Title\n\nprose\n\n{BEGIN}\nstale table\n{END}\n\nmore prose\n")
    update(doc)
    text = doc.read_text()
    assert text.startswith("# Title\n\nprose\n\n") and text.endswith(f"{END}\n\nmore prose\n")
    assert "stale table" not in text and block(text).strip() == markdown().strip()
    assert list(tmp_path.iterdir()) == [doc]  # written through a temporary file, renamed
    update(doc)
    assert doc.read_text() == text  # idempotent
    with pytest.raises(ValueError, match="no <!-- schema:begin -->"):
        block("# no markers")
