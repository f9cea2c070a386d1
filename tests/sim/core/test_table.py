"""One renderer lays out a table's rows for the terminal, Markdown and HTML; the run's
table (rectform run's stdout, the GitHub step summary, the report's overview) is the same
cells in each, peak speed, mu3 needed / set and stalls among them."""

from __future__ import annotations

from html.parser import HTMLParser

from sim.ci.digest import COLUMNS, key_metrics, table_row
from sim.cli import main
from sim.core import table

HEAD = ("a", "bb")
ROWS = [["x|y", "1"], ["<z>", "22"]]


class _Cells(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.cells: list[str] = []

    def handle_data(self, data: str) -> None:
        if self.lasttag in ("td", "th"):
            self.cells.append(data)


def test_the_three_layouts_of_the_same_rows():
    assert table.text(HEAD, ROWS) == "a    bb\nx|y  1\n<z>  22\n"
    assert table.markdown(HEAD, ROWS) == "| a | bb |\n|---|---|\n| x\\|y | 1 |\n| <z> | 22 |\n"
    parser = _Cells()
    parser.feed(table.html(HEAD, ROWS, "t", ["r1", "r2"], ["", "n"]))
    assert parser.cells == ["a", "bb", "x|y", "1", "<z>", "22"]  # escaped, read back
    assert '<tr class="r1"><td>x|y</td><td class="n">1</td></tr>' in table.html(
        HEAD, ROWS, row_classes=["r1", "r2"], column_classes=["", "n"])


def test_the_run_table_shows_speed_mu3_and_stalls(tmp_path, data_dir, capsys):
    assert main(["run", str(data_dir / "tiny.yaml"), "--no-video", "--no-progress",
                 "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    from sim.core.summary import read_summary
    summary = read_summary(tmp_path / "tiny" / "summary.json")
    cells = table_row(summary)
    head = lines.index(next(x for x in lines if x.startswith("scenario ")))
    assert lines[head:head + 2] == table.text(COLUMNS, [cells]).splitlines()
    row = dict(zip(COLUMNS, cells, strict=True))
    entry = summary["entry_speed"]
    assert row["peak speed"] == f"{summary['peak_speed']['value']:.2f}"
    assert row["mu3 needed / set"] == f"{entry['mu3_bound']:.3g} / {entry['mu3']:g}"
    assert row["stalls"] == "none"
    metrics = key_metrics(summary)
    assert metrics["peak_speed"] == summary["peak_speed"]["value"]
    assert (metrics["mu3_needed"], metrics["mu3_set"], metrics["stalls"]) == (
        entry["mu3_bound"], entry["mu3"], 0)


def test_a_stall_and_a_short_mu3_show_in_the_row(tmp_path, data_dir):
    # Negative control of the row above: the same summary with a stall and an entry that
    # needed more than the mu3 set.
    assert main(["run", str(data_dir / "tiny.yaml"), "--no-video", "--no-progress",
                 "--out", str(tmp_path)]) == 0
    from sim.core.summary import read_summary
    summary = read_summary(tmp_path / "tiny" / "summary.json")
    summary["stalls"] = [{"start": 2.1, "end": 9.0, "ongoing": False, "kind": "agent-agent",
                          "pairs": {}, "pair_counts": {}, "error": 1.58,
                          "speed": {"mean": 0.1, "max": 0.2}}]
    summary["entry_speed"]["mu3_bound"] = 6.0
    row = dict(zip(COLUMNS, table_row(summary), strict=True))
    assert row["stalls"] == "1 from 2.1 s"
    assert row["mu3 needed / set"] == "6 / 5 !"


def test_a_huge_peak_speed_keeps_its_cell_short(tmp_path, data_dir):
    # A controller that drives the boxes off to 1e300 m/s must not print 300 digits.
    assert main(["run", str(data_dir / "tiny.yaml"), "--no-video", "--no-progress",
                 "--out", str(tmp_path)]) == 0
    from sim.core.summary import read_summary
    summary = read_summary(tmp_path / "tiny" / "summary.json")
    row = dict(zip(COLUMNS, table_row(summary), strict=True))
    assert row["peak speed"] == format(summary["peak_speed"]["value"], ".2f")  # as before
    summary["peak_speed"]["value"] = 1e300
    assert dict(zip(COLUMNS, table_row(summary), strict=True))["peak speed"] == "1e+300"
