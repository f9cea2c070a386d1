"""``rectform schema`` prints the shipped JSON Schema, which is the scenario model's own."""

from __future__ import annotations

import json

import pytest

from sim import cli
from sim.core.errors import ExitCode
from sim.scenario import json_schema


def test_shipped_schema_is_the_generated_one() -> None:
    fresh = json.dumps(json_schema(), indent=2) + "\n"
    assert cli.SCHEMA.read_text(encoding="utf-8") == fresh, (
        "sim/scenario.schema.json is stale: regenerate it with "
        "`rectform schema --fresh > sim/scenario.schema.json`")


def test_schema_command_prints_the_file_and_fresh_prints_the_model(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["schema"]) == ExitCode.OK
    shipped = capsys.readouterr().out
    assert shipped == cli.SCHEMA.read_text(encoding="utf-8")
    assert cli.main(["schema", "--fresh"]) == ExitCode.OK
    assert json.loads(capsys.readouterr().out) == json.loads(shipped)
    assert "properties" in json.loads(shipped)  # a real schema, not an empty object
