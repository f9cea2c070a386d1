"""The figures of README.md and docs/ are what the committed records give: a hand edit, or a
record that moved without its figure, fails naming the figure."""

from __future__ import annotations

import shutil

from tools.figures.__main__ import main
from tools.figures.blocks import DOCUMENTS, FIGURES, stale


def _copy(root, tmp_path):
    for doc in DOCUMENTS:
        (tmp_path / doc).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(root / doc, tmp_path / doc)
    shutil.copytree(root / "scenarios", tmp_path / "scenarios")
    shutil.copytree(root / "docs" / "records", tmp_path / "docs" / "records")
    shutil.copytree(root / "docs" / "examples", tmp_path / "docs" / "examples")
    (tmp_path / "videos").mkdir()
    for f in (root / "videos").glob("*.json"):
        shutil.copy(f, tmp_path / "videos" / f.name)
    return tmp_path


def test_the_committed_figures_are_what_the_records_give(root):
    assert stale(root) == []


def test_every_figure_is_in_a_document(root):
    text = "".join((root / d).read_text() for d in DOCUMENTS)
    for name in FIGURES:
        assert f"<!-- figure: {name} -->" in text


def test_a_hand_edited_figure_is_named(root, tmp_path, capsys):
    tree = _copy(root, tmp_path)
    readme = tree / "README.md"
    text = readme.read_text()
    start = text.index("<!-- figure: results -->")
    row = text.index("| theorem1_swap |", start)
    edited = text[:row] + text[row:].replace(" | yes | ", " | NO | ", 1)
    readme.write_text(edited)
    assert main(["--check", "--root", str(tree)]) == 1
    assert "README.md: figure 'results'" in capsys.readouterr().err
    assert main(["--root", str(tree)]) == 0  # writing puts it back
    assert readme.read_text() == text
    assert main(["--check", "--root", str(tree)]) == 0


def test_a_record_that_moved_makes_its_figure_stale(root, tmp_path):
    tree = _copy(root, tmp_path)
    rec = tree / "videos" / "theorem1_swap.json"
    rec.write_text(rec.read_text().replace('"contact_count": 0', '"contact_count": 7', 1))
    assert stale(tree) == ["README.md: figure 'results' differs from what videos/*.json "
                           "give (python -m tools.figures writes it)"]
