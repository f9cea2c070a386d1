"""summary.json has one type (sim/core/summary.py): a run writes it once, of the current
schema_version, with every key the type names; a summary of another version is refused with
both versions named; ``rectform schema --summary`` prints the type's JSON Schema."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from pydantic import TypeAdapter, ValidationError

import sim.record.results
from sim.cli import main
from sim.core.summary import (
    SCHEMA_VERSION,
    Summary,
    SummaryError,
    SummaryVersionError,
    json_schema,
    read_summary,
)
from sim.pipeline.runner import run
from sim.record.summary import TIMINGS

TYPE = TypeAdapter(Summary)


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory, data_dir: Path) -> Path:
    """tiny's summary.json, as ``sim.run(..., out=...)`` writes it."""
    out = tmp_path_factory.mktemp("summary")
    run(data_dir / "tiny.yaml", out=out)
    return out / "summary.json"


def test_a_written_summary_is_of_the_type_and_its_version(written):
    summary = read_summary(written)
    assert summary["schema_version"] == SCHEMA_VERSION
    TYPE.validate_python(summary)  # every key the type names, of its type


def test_the_type_check_fails_on_a_summary_missing_a_block(written):
    # Negative control of the test above: the validation can fail.
    data = json.loads(written.read_text())
    del data["formation"]
    with pytest.raises(ValidationError, match="formation"):
        TYPE.validate_python(data)


@pytest.mark.parametrize("found", [0, 2, None])
def test_a_summary_of_another_version_is_refused_naming_both(written, tmp_path, found):
    data = json.loads(written.read_text())
    if found is None:
        del data["schema_version"]
    else:
        data["schema_version"] = found
    other = tmp_path / "summary.json"
    other.write_text(json.dumps(data))
    shown = "none" if found is None else str(found)
    with pytest.raises(SummaryVersionError,
                       match=f"schema_version {shown}; this rectform reads schema_version "
                             f"{SCHEMA_VERSION}"):
        read_summary(other)


def test_the_report_refuses_a_summary_of_another_version(written, tmp_path, capsys):
    run_dir = tmp_path / "out" / "tiny"
    run_dir.mkdir(parents=True)
    data = json.loads(written.read_text())
    (run_dir / "summary.json").write_text(json.dumps(data))
    assert main(["report", str(tmp_path / "out")]) == 0  # negative control: this version
    capsys.readouterr()
    data["schema_version"] = SCHEMA_VERSION + 1
    (run_dir / "summary.json").write_text(json.dumps(data))
    assert main(["report", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert (f"summary of schema_version {SCHEMA_VERSION + 1}; this rectform reads "
            f"schema_version {SCHEMA_VERSION}") in err


@pytest.mark.parametrize(("edit", "message"), [
    (lambda d: d.update(min_clearance="x"),
     "min_clearance: got 'x'; allowed: a valid dictionary"),
    (lambda d: d["min_clearance"]["agents"].update(pymunk="near"),
     "min_clearance.agents.pymunk: got 'near'; allowed: a valid number"),
    (lambda d: d.pop("steps"), "steps: missing; allowed: a summary with every required key"),
    (lambda d: d.update(passed=[1] * 1000), "passed: got [1, 1, 1, "),
])
def test_a_summary_out_of_its_layout_is_refused_naming_the_field(written, tmp_path, capsys,
                                                                  edit, message):
    data = json.loads(written.read_text())
    edit(data)
    run_dir = tmp_path / "out" / "tiny"
    run_dir.mkdir(parents=True)
    (run_dir / "summary.json").write_text(json.dumps(data))
    with pytest.raises(SummaryError, match="^" + re.escape(f"{run_dir / 'summary.json'}: "
                                                           f"{message}")):
        read_summary(run_dir / "summary.json")
    assert main(["report", str(tmp_path / "out")]) == 2  # a message, not a traceback
    assert message in capsys.readouterr().err


def test_a_summary_with_keys_the_layout_does_not_know_is_read(written, tmp_path):
    # Negative control of the test above, and a later version's additions stay readable.
    data = json.loads(written.read_text()) | {"a_later_key": {"any": "thing"}}
    (tmp_path / "summary.json").write_text(json.dumps(data))
    assert read_summary(tmp_path / "summary.json")["a_later_key"] == {"any": "thing"}


def test_schema_summary_prints_the_types_json_schema(capsys):
    assert main(["schema", "--summary"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json_schema()
    assert "schema_version" in printed["required"]
    assert printed["$defs"]["Formation"]["properties"]["final_error"]["type"] == "number"


def test_every_committed_record_holds_a_summary_of_this_version(root):
    records = sorted((root / "videos").glob("*.json"))
    assert records
    for path in records:
        summary = json.loads(path.read_text())["summary"]
        assert summary["schema_version"] == SCHEMA_VERSION, path.name
        # a record keeps the summary without its timings (they are the machine's)
        TYPE.validate_python(summary | {p[0]: 0.0 for p in TIMINGS if len(p) == 1})


def test_a_run_with_controls_writes_its_summary_once(data_dir, tmp_path, monkeypatch):
    writes: list[Path] = []
    write = sim.record.results.write_summary

    def counted(path, summary):
        writes.append(Path(path))
        write(path, summary)

    monkeypatch.setattr(sim.record.results, "write_summary", counted)
    code = main(["run", str(data_dir / "tiny.yaml"), "--no-video", "--no-progress",
                 "--controls", "--workers", "1", "--out", str(tmp_path / "out")])
    assert code in (0, 1)
    assert writes == [tmp_path / "out" / "tiny" / "summary.json"]
    summary = read_summary(writes[0])
    assert "certificates" in summary and "controls" in summary
