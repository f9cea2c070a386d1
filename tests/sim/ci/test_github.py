"""On GitHub Actions: ``::error`` annotations on the scenario file's line, and the step
summary (CommonMark, rendered here by markdown-it-py as GitHub renders it: a heading, the
table, one paragraph and one list per failing scenario); neither anywhere else."""

from __future__ import annotations

from pathlib import Path

import pytest
from markdown_it import MarkdownIt

from sim.ci.case import Row
from sim.ci.digest import COLUMNS
from sim.ci.github import error_command, summary_markdown
from sim.cli import main

#: CommonMark with GitHub's pipe tables.
MD = MarkdownIt("commonmark").enable("table")


def _text(inline) -> str:
    """The rendered text of an inline token."""
    return "".join(c.content if c.type in ("text", "code_inline") else " "
                   for c in inline.children if c.type in ("text", "code_inline", "softbreak"))


def structure(markdown: str) -> list[tuple[str, object]]:
    """The top-level blocks of ``markdown`` as rendered: ``("heading", text)``,
    ``("table", rows of cell texts)``, ``("paragraph", text)``, ``("list", item texts)``."""
    out: list[tuple[str, object]] = []
    tokens = MD.parse(markdown)
    for k, tok in enumerate(tokens):
        if tok.level != 0 or not tok.type.endswith("_open"):
            continue
        end = next(j for j in range(k + 1, len(tokens))
                   if tokens[j].level == 0 and tokens[j].type == tok.type[:-5] + "_close")
        inner = tokens[k + 1:end]
        inlines = [_text(t) for t in inner if t.type == "inline"]
        if tok.type == "heading_open":
            out.append(("heading", inlines[0]))
        elif tok.type == "paragraph_open":
            out.append(("paragraph", inlines[0]))
        elif tok.type == "bullet_list_open":
            out.append(("list", inlines))
        elif tok.type == "table_open":
            cells, row = [], []
            for t in inner:
                if t.type == "tr_close":
                    cells.append(row)
                    row = []
                elif t.type == "inline":
                    row.append(_text(t))
            out.append(("table", cells))
    return out


def _row(name: str, kind: str, problems: list[str]) -> Row:
    return Row(name, f"gates/{name}.yaml", kind, [name, kind, *["1"] * (len(COLUMNS) - 2)],
               problems)


ROWS = [_row("ok", "passed", []),
        _row("two_broken", "failed", ["expectation a_b failed: expected 1, observed 0",
                                      "- *starts* like a list | with a pipe"]),
        _row("typo", "invalid", ["1. gains.mu3: got -1; allowed: > 0 [see <docs>]"])]


def test_the_step_summary_renders_as_commonmark_blocks():
    assert structure(summary_markdown(ROWS)) == [
        ("heading", "rectform: 1 of 3 scenarios passed"),
        ("table", [list(COLUMNS), ["ok", "✅ passed", *["1"] * (len(COLUMNS) - 2)],
                   ["two_broken", "❌ failed", *["1"] * (len(COLUMNS) - 2)],
                   ["typo", "❌ invalid", *["1"] * (len(COLUMNS) - 2)]]),
        ("paragraph", "two_broken (gates/two_broken.yaml):"),
        ("list", ["expectation a_b failed: expected 1, observed 0",
                  "- *starts* like a list | with a pipe"]),
        ("paragraph", "typo (gates/typo.yaml):"),
        ("list", ["1. gains.mu3: got -1; allowed: > 0 [see <docs>]"]),
    ]


def test_the_structure_check_fires_on_blocks_without_blank_lines():
    # Negative control: the next scenario's name right under a list item continues it.
    text = summary_markdown(ROWS).replace("\n\n**", "\n**")
    blocks = structure(text)
    assert ("paragraph", "typo (gates/typo.yaml):") not in blocks
    assert blocks != structure(summary_markdown(ROWS))


def _line_of(path: Path, text: str) -> int:
    return next(k for k, line in enumerate(path.read_text().splitlines(), 1) if text in line)


@pytest.fixture
def gates(tmp_path: Path, data_dir: Path) -> Path:
    """A repository with a passing and a failing scenario under ``gates/``."""
    tiny = (data_dir / "tiny.yaml").read_text()
    (tmp_path / "gates").mkdir()
    (tmp_path / "gates" / "ok.yaml").write_text(tiny.replace("name: tiny", "name: tiny_ok"))
    (tmp_path / "gates" / "broken.yaml").write_text(
        tiny.replace("name: tiny", "name: tiny_broken")
        .replace("collision_free: true", "contacts_at_least: 1"))
    return tmp_path


@pytest.fixture
def actions(gates: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """GitHub Actions' environment, the checkout being ``gates``; returns the summary file."""
    summary = gates / "step_summary.md"
    summary.write_text("earlier step\n")
    monkeypatch.setenv("GITHUB_ACTIONS", "true")
    monkeypatch.setenv("GITHUB_WORKSPACE", str(gates))
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    monkeypatch.chdir(gates)
    return summary


def test_invalid_input_is_annotated_on_its_line(gates, actions, capsys):
    bad = gates / "gates" / "typo.yaml"
    bad.write_text((gates / "gates" / "ok.yaml").read_text().replace("mu3: 5.0", "mu3: -1"))
    assert main(["run", "gates", "--no-video"]) == 2
    out = capsys.readouterr().out
    line = _line_of(bad, "mu3: -1")
    (ann,) = [x for x in out.splitlines() if x.startswith("::error")]
    assert ann.startswith(f"::error file=gates/typo.yaml,line={line},title=invalid scenario::")
    assert "gains.mu3: got -1" in ann
    text = actions.read_text()
    assert text.startswith("earlier step\n")  # appended, not replaced
    assert "| typo | ❌ invalid |" in text and "gains.mu3" in text


def test_failed_expectations_annotated_and_summarised(gates, actions, capsys):
    assert main(["run", "gates", "--no-video", "--no-progress"]) == 1
    out = capsys.readouterr().out
    broken = gates / "gates" / "broken.yaml"
    (ann,) = [x for x in out.splitlines() if x.startswith("::error")]
    line = _line_of(broken, "contacts_at_least")
    assert ann.startswith(f"::error file=gates/broken.yaml,line={line},")
    assert ann.endswith("::tiny_broken: expectation contacts_at_least failed: expected 1, "
                        "observed 0")
    text = actions.read_text()
    assert "### rectform: 1 of 2 scenarios passed" in text
    rows = [x for x in text.splitlines() if x.startswith("| tiny_")]
    assert len(rows) == 2
    assert any(r.startswith("| tiny_ok | ✅ passed |") for r in rows)
    assert any(r.startswith("| tiny_broken | ❌ failed |") for r in rows)
    assert ("list", ["expectation contacts_at_least failed: expected 1, observed 0"]) in (
        structure(text.removeprefix("earlier step\n")))


def test_nothing_for_github_outside_github(gates, monkeypatch, capsys):
    for var in ("GITHUB_ACTIONS", "GITHUB_STEP_SUMMARY", "GITHUB_WORKSPACE"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.chdir(gates)
    assert main(["run", "gates", "--no-video", "--no-progress"]) == 1
    assert "::error" not in capsys.readouterr().out
    assert not (gates / "step_summary.md").exists()


def test_workflow_command_encoding():
    cmd = error_command("100% sure\nsecond line", "a,b:c.yaml", 7, "t: x", env={})
    assert cmd == "::error file=a%2Cb%3Ac.yaml,line=7,title=t%3A x::100%25 sure%0Asecond line"
    assert error_command("plain", env={}) == "::error::plain"
