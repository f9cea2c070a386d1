"""docs/robustness.md's table of margins is the one tools.margin_table computes."""

from __future__ import annotations

import pytest

from tools.doc_block import generated_block
from tools.margin_table import BEGIN, DOC, END, markdown, update


def test_the_doc_is_current():
    text = DOC.read_text(encoding="utf-8")
    assert generated_block(text, BEGIN, END).strip() == markdown().strip(), (
        "docs/robustness.md is stale: run python -m tools.margin_table")


def test_the_table_holds_the_independent_value():
    rows = [r for r in markdown().splitlines() if r.startswith("| 1.5 |")]
    assert len(rows) == 1 and "| 0.4896 |" in rows[0] and "| 0.4700 | 47 |" in rows[0]


def test_update_rewrites_only_the_block(tmp_path):
    doc = tmp_path / "robustness.md"
    doc.write_text(f"head\n{BEGIN}\nold\n{END}\ntail\n", encoding="utf-8")
    update(doc)
    text = doc.read_text(encoding="utf-8")
    assert text.startswith(f"head\n{BEGIN}\n") and text.endswith(f"{END}\ntail\n")
    assert "old" not in text and "| 1.5 |" in text
    doc.write_text("no markers\n", encoding="utf-8")
    with pytest.raises(ValueError, match="margins:begin"):
        update(doc)
