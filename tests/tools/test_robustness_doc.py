"""docs/robustness.md's measured block: written by tools.robustness_doc, and quoting the
predictions the code makes today (re-measuring takes minutes: the rates are not re-run)."""

from __future__ import annotations

from controllers.delay import delay_margin
from controllers.misalignment import misalignment_limit
from sim.scenario import load
from tools.doc_block import generated_block
from tools.robustness_doc import BEGIN, DOC, END, MEASURED, measured_table
from tools.robustness_measured import Measured


def test_the_measured_block_quotes_todays_predictions():
    block = generated_block(DOC.read_text(encoding="utf-8"), BEGIN, END)
    law = load(MEASURED).build()
    m = delay_margin(law.law, law.dt, law.substeps)
    assert f"predicted: sampled {m.sampled:.4f} s, continuous {m.continuous:.4f} s." in block
    assert f"predicted: common_bias {misalignment_limit(law.law, 1.0):.4f} rad." in block
    assert "| paper | 0.00 |" in block and "| cbf | 0.60 |" in block


def testmeasured_table_layout():
    m = Measured("latency", (0.4, 0.5), (-0.01, 0.01), 0.45, {"sampled": 0.47, "x": None})
    lines = measured_table(m, "s")
    assert lines[2:4] == ["| 0.40 | -0.01000 |", "| 0.50 | +0.01000 |"]
    assert "Measured: **0.4500 s**; predicted: sampled 0.4700 s." in lines
