"""Every failure cause a run can record has plain words and a one-line explanation in the
report's glossary, and the report uses those words for a run's causes."""

from __future__ import annotations

from sim.record.causes import CAUSES, NONE_FOUND
from sim.report import glossary


def test_every_cause_has_plain_words_and_one_line():
    assert set(glossary.CAUSES) == {*CAUSES, NONE_FOUND}
    for key, (words, line) in glossary.CAUSES.items():
        assert words and "_" not in words, key
        assert line.endswith(".") and "\n" not in line, key


def test_counts_in_plain_words_most_frequent_first():
    assert glossary.counted({"none found": 2, "entry_speed_above_mu3": 2,
                             "vertex_switch": 1}) == (
        "came in too fast for mu3 (2), no cause found (2), boxes turned corner to edge (1)")
