"""``rectform report`` / ``run --report``: a static page that parses, references only files
that exist (nothing online), shows a failing scenario as failing, and a sweep's rates."""

from __future__ import annotations

import json
import shutil
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote

import pytest

from sim.cli import main
from sim.report import ReportError, write_report


class _Page(HTMLParser):
    """The references, sections and text of a page; raises on unbalanced tags."""

    VOID = frozenset({"meta", "img", "source", "br", "hr", "link", "input"})

    def __init__(self) -> None:
        super().__init__()
        self.refs: list[str] = []
        self.tags: list[str] = []
        self.open: list[str] = []
        self.sections: dict[str, dict[str, object]] = {}
        self.rows: list[tuple[str, str]] = []
        self._section: str | None = None
        self._text: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        if tag not in self.VOID:
            self.open.append(tag)
        for key in ("href", "src", "poster"):
            if a.get(key):
                self.refs.append(a[key])
        if tag == "section":
            self._section = a.get("id") or a.get("class")
            self.sections[self._section] = {"class": a.get("class"), "tags": []}
        if self._section is not None:
            self.sections[self._section]["tags"].append((tag, a))
        if tag == "tr" and a.get("class"):
            self.rows.append((a["class"], ""))

    def handle_endtag(self, tag):
        assert self.open and self.open[-1] == tag, f"</{tag}> closes {self.open[-1:]}"
        self.open.pop()
        if tag == "section":
            self._section = None

    def handle_data(self, data):
        self._text.append(data)
        if self.rows and not self.rows[-1][1] and data.strip():
            self.rows[-1] = (self.rows[-1][0], data.strip())

    @property
    def text(self) -> str:
        return " ".join(self._text)


def _parse(page: Path) -> _Page:
    p = _Page()
    p.feed(page.read_text(encoding="utf-8"))
    p.close()
    assert not p.open, f"unclosed: {p.open}"
    return p


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory, data_dir: Path) -> dict[str, Path]:
    """A sweep, then ``run --report`` over a passing and a failing scenario with video."""
    from sim.sweep import sweep

    tmp = tmp_path_factory.mktemp("report")
    tiny = (data_dir / "tiny.yaml").read_text()
    noisy = tmp / "noisy.yaml"
    noisy.write_text(tiny.replace("name: tiny", "name: tiny_sweep") + (
        "randomize:\n  position: {dist: normal, sigma: 0.05}\n"))
    sweep(noisy, 2, workers=1, out=tmp / "out" / "sweeps" / "tiny_sweep")
    (tmp / "gates").mkdir()
    (tmp / "gates" / "ok.yaml").write_text(tiny.replace("name: tiny", "name: tiny_ok"))
    (tmp / "gates" / "broken.yaml").write_text(
        tiny.replace("name: tiny", "name: tiny_broken")
        .replace("collision_free: true", "contacts_at_least: 1"))
    code = main(["run", str(tmp / "gates"), "--out", str(tmp / "out"), "--video-dir",
                 str(tmp / "videos"), "--size", "160x112", "--no-progress", "--report"])
    assert code == 1
    return {"tmp": tmp, "out": tmp / "out", "page": tmp / "out" / "index.html"}


def test_every_reference_exists_and_nothing_is_online(site):
    page = _parse(site["page"])
    assert page.refs
    for ref in page.refs:
        if ref.startswith("#"):
            continue
        assert ":" not in ref and not ref.startswith("//"), f"not a relative file: {ref}"
        assert (site["out"] / unquote(ref)).is_file(), ref
    anchors = {ref[1:] for ref in page.refs if ref.startswith("#")}
    assert anchors <= set(page.sections), anchors - set(page.sections)
    assert "script" not in page.tags


def test_a_failing_scenario_shows_as_failing(site):
    page = _parse(site["page"])
    rows = dict((name, cls) for cls, name in page.rows if name.startswith("tiny_"))
    assert rows == {"tiny_broken": "fail", "tiny_ok": "pass"}
    broken = next(s for k, s in page.sections.items() if "tiny_broken" in k)
    assert broken["class"] == "run fail"
    assert "FAILED" in page.text
    assert "expectation contacts_at_least failed: expected 1, observed 0" in page.text


def test_video_with_its_poster_the_plots_and_the_summary(site):
    page = _parse(site["page"])
    ok = next(s for k, s in page.sections.items() if "tiny_ok" in k)
    tags = ok["tags"]
    (video,) = [a for t, a in tags if t == "video"]
    assert video["poster"].endswith("tiny_ok.poster.png")
    assert next(a["src"] for t, a in tags if t == "source").endswith("tiny_ok.mp4")
    imgs = [a["src"] for t, a in tags if t == "img"]
    assert any(src.endswith("tiny_ok.png") for src in imgs)  # the plots
    links = [a["href"] for t, a in tags if t == "a"]
    assert any(h.endswith("tiny_ok/summary.json") for h in links)


def test_a_sweep_gets_its_rates_and_plot(site):
    page = _parse(site["page"])
    (sweep,) = [s for s in page.sections.values() if str(s["class"]).startswith("sweep")]
    srcs = [a.get("src", "") for t, a in sweep["tags"] if t == "img"]
    assert any(src.endswith("sweep.png") for src in srcs)
    data = json.loads((site["out"] / "sweeps" / "tiny_sweep" / "sweep.json").read_text())
    r = data["rates"]["collision_free"]
    assert f"{r['count']} / {r['runs']}" in page.text
    assert "collision free" in page.text and "95% CI" in page.text


def test_contacts_are_listed(site, tmp_path):
    # A run with contacts: the passing run's summary with two contacts written in.
    folder = tmp_path / "out" / "touching"
    shutil.copytree(site["out"] / "tiny_ok", folder)
    s = json.loads((folder / "summary.json").read_text())
    s["contacts"] = [{"t": 0.25, "kind": "agent-agent", "i": 0, "j": 2, "point": [1.5, -0.5],
                      "depth": 0.001},
                     {"t": 0.5, "kind": "agent-obstacle", "i": 1, "j": 0, "point": [0.0, 2.0],
                      "depth": 0.002}]
    s["contact_count"] = 2
    assert s["failures"]["events"] == 0  # the passing run had none
    s["failures"] = {"events": 2, "by_cause": {"vertex_switch": 1, "none found": 1},
                     "first": []}
    (folder / "summary.json").write_text(json.dumps(s))
    page = _parse(write_report(tmp_path / "out"))
    assert "2 contact(s) (pymunk)" in page.text
    assert "agent-obstacle" in page.text and "1.5, -0.5" in page.text
    # what preceded them, in the glossary's plain words; nothing said without events
    assert "What preceded them (2 contacts and lost links" in page.text
    assert "no cause found (1), boxes turned corner to edge (1)" in page.text
    assert "What preceded" not in _parse(site["page"]).text
    # the scenario's names stand beside the indices; a default name (a1, o0) adds nothing
    assert "0 2 1.5, -0.5" in " ".join(page.text.split())
    s["names"] = {"agents": ["cart_west", "a1", "cart_east"], "obstacles": ["rack"]}
    (folder / "summary.json").write_text(json.dumps(s))
    named = " ".join(_parse(write_report(tmp_path / "out")).text.split())
    assert "0 (cart_west) 2 (cart_east) 1.5, -0.5" in named
    assert "agent-obstacle 1 0 (rack) 0, 2" in named
    # the glossary explains each cause, with its key as in summary.json
    assert "Glossary of failure causes" in page.text
    assert "came in too fast for mu3  entry_speed_above_mu3" in page.text


def test_report_subcommand(site, capsys, monkeypatch):
    opened = []
    monkeypatch.setattr("webbrowser.open", opened.append)
    site["page"].unlink()
    assert main(["report", str(site["out"]), "--video-dir", str(site["tmp"] / "videos"),
                 "--open"]) == 0
    assert site["page"].is_file()
    assert opened == [site["page"].resolve().as_uri()]
    assert _parse(site["page"]).refs


def test_nothing_to_report_is_invalid_input(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "no summary.json, sweep.json, robustness.json or leaderboard.json" in (
        capsys.readouterr().err)
    assert main(["report", str(tmp_path / "missing")]) == 2
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "summary.json").write_text("{not json")
    with pytest.raises(ReportError, match=r"summary\.json: cannot read it"):
        write_report(tmp_path)
    assert not (tmp_path / "index.html").exists()


@pytest.mark.parametrize(("key", "value"), [("rates", "x"), ("failing", 7),
                                            ("scenario", None), ("files", {"rows": 3})])
def test_a_sweep_json_out_of_its_layout_is_refused_naming_it(site, tmp_path, capsys, key,
                                                              value):
    source = site["out"] / "sweeps" / "tiny_sweep"
    copy = tmp_path / "out" / "tiny_sweep"
    shutil.copytree(source, copy)
    assert main(["report", str(tmp_path / "out")]) == 0  # negative control: as written
    data = json.loads((copy / "sweep.json").read_text()) | {key: value}
    (copy / "sweep.json").write_text(json.dumps(data))
    (tmp_path / "out" / "index.html").unlink()
    code = main(["report", str(tmp_path / "out")])
    err = capsys.readouterr().err
    if key == "files":  # names no file: the sweep's section goes without those links
        assert code == 0, err
        return
    assert code == 2 and "Traceback" not in err
    assert f"{copy / 'sweep.json'}: not a result this rectform reads" in err
    assert not (tmp_path / "out" / "index.html").exists()


def test_run_report_needs_out(data_dir, capsys):
    assert main(["run", str(data_dir / "tiny.yaml"), "--report"]) == 2
    assert "--report" in capsys.readouterr().err


def test_peak_speed_mu3_and_stalls_are_shown(site, tmp_path):
    # the passing run has no stall: the page says so, beside its peak speed and mu3 margin
    plain = _parse(site["page"]).text
    assert "No stall." in plain and "Peak speed " in plain and "it needed mu3" in plain
    # the same summary with a stall written in lists it, from when and to when
    folder = tmp_path / "out" / "held"
    shutil.copytree(site["out"] / "tiny_ok", folder)
    s = json.loads((folder / "summary.json").read_text())
    s["stalls"] = [{"start": 2.1, "end": 9.0, "ongoing": True, "kind": "agent-agent",
                    "pairs": {"agent-agent": [[0, 2]]}, "pair_counts": {"agent-agent": 1},
                    "error": 1.58, "speed": {"mean": 0.1, "max": 0.2}}]
    (folder / "summary.json").write_text(json.dumps(s))
    page = _parse(write_report(tmp_path / "out")).text
    assert "1 stall(s): agents held at a barrier while the formation error fell slower " \
        "than the linear law predicts" in page
    assert "9 (open at the end)" in page and "No stall." not in page
