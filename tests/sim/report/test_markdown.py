"""The README's results table is printed from the runs' summaries."""

from __future__ import annotations

import json

from sim.pipeline.runner import run
from sim.report.markdown import HEADER, main, row, table


def test_a_run_gives_one_row_of_the_table(data_dir, tmp_path, capsys):
    res = run(data_dir / "tiny.yaml", out=tmp_path / "tiny")
    cells = row(res.summary)
    assert len(cells) == len(HEADER)
    assert cells[0] == res.summary["scenario"]
    assert cells[2] == ("yes" if res.passed else "NO")
    lines = table([res.summary]).splitlines()
    assert len(lines) == 3 and lines[2].count("|") == len(HEADER) + 1
    assert main([str(tmp_path)]) == 0
    assert capsys.readouterr().out == table([json.loads(
        (tmp_path / "tiny" / "summary.json").read_text())])


def test_an_empty_folder_is_an_error(tmp_path, capsys):
    assert main([str(tmp_path)]) == 2
    assert "no <scenario>/summary.json" in capsys.readouterr().err
