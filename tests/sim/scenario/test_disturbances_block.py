"""A bad ``disturbances:`` block is refused before anything runs: the error names the
field, its YAML line, the value and what is allowed, and ``rectform validate`` exits 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.cli import main
from sim.scenario import ScenarioError, loads

GOOD = """disturbances:
  actuation: {max_accel: 2.0, rate_limit: 20.0, noise: 0.05, gain_noise: 0.1, latency: 0.02}
  sensing: {noise: 0.01, heading_noise: 0.01, dropout: 0.05, latency: 0.05, heading_bias: 0.1}
  comms: {latency: [0.05, 0.1], loss: 0.2}
  faults: [{agent: 2, at: 0.5, kind: halt}, {agent: a1, at: 0.2, kind: silent}]
  environment: {wind: [1.0, 0.0], gust: {std: 0.5, tau: 2.0}}
"""

BAD = [
    ("  comms: {latency: -0.1}\n", "disturbances.comms.latency", "-0.1",
     "greater than or equal to 0"),
    ("  comms: {latency: [0.2, 0.1]}\n", "disturbances.comms.latency", "[0.2, 0.1]",
     "min <= max"),
    ("  comms: {latency: [-0.1, 0.1]}\n", "disturbances.comms.latency[0]", "-0.1",
     "greater than or equal to 0"),
    ("  comms: {loss: 1.0}\n", "disturbances.comms.loss", "1.0", "less than 1"),
    ("  comms: {loss: -0.01}\n", "disturbances.comms.loss", "-0.01",
     "greater than or equal to 0"),
    ("  sensing: {dropout: 1.5}\n", "disturbances.sensing.dropout", "1.5", "less than 1"),
    ("  sensing: {noise: .nan}\n", "disturbances.sensing.noise", "nan", "finite"),
    ("  actuation: {max_accel: .inf}\n", "disturbances.actuation.max_accel", "inf", "finite"),
    ("  actuation: {latency: 2.0}\n", "disturbances.actuation.latency", "2", "within the run"),
    ("  actuation: {speed: 2.0}\n", "disturbances.actuation.speed", "'speed'",
     "allowed keys: gain_noise, noise, rate_limit, max_accel, latency"),
    ("  sensing: {heading_bias: [0.1, 0.2]}\n", "disturbances.sensing.heading_bias", "2",
     "one angle per agent (3)"),
    ("  faults: [{agent: 7, at: 0.5, kind: halt}]\n", "disturbances.faults[0].agent", "7",
     "0..2"),
    ("  faults: [{agent: zed, at: 0.5, kind: halt}]\n", "disturbances.faults[0].agent",
     "'zed'", "agent name"),
    ("  faults: [{agent: 1, at: 5.0, kind: halt}]\n", "disturbances.faults[0].at", "5",
     "within the run"),
    ("  faults: [{agent: 1, at: 0.5, kind: explode}]\n", "disturbances.faults[0].kind",
     "explode", "'halt', 'coast', 'freeze' or 'silent'"),
    ("  faults: [{agent: 1, at: 0.5, kind: halt}, {agent: 1, at: 0.6, kind: coast}]\n",
     "disturbances.faults[1].agent", "1", "one fault per agent"),
    ("  environment: {gust: {std: 0.5, tau: 0.0}}\n", "disturbances.environment.gust.tau",
     "0", "greater than 0"),
]


def tiny(data_dir: Path, block: str) -> str:
    return (data_dir / "tiny.yaml").read_text() + block


def test_the_full_block_is_accepted(data_dir: Path) -> None:
    setup = loads(tiny(data_dir, GOOD), "tiny.yaml").build()
    assert setup.fault_agents == (2, 1)
    assert setup.disturbances is not None and setup.disturbances.comms.latency == (0.05, 0.1)


@pytest.mark.parametrize(("line", "field", "value", "allowed"), BAD,
                         ids=[b[1] + ":" + b[2] for b in BAD])
def test_a_bad_value_names_field_line_value_and_what_is_allowed(
        data_dir: Path, line: str, field: str, value: str, allowed: str) -> None:
    text = tiny(data_dir, "disturbances:\n" + line)
    with pytest.raises(ScenarioError) as exc:
        loads(text, "tiny.yaml").build()
    message = str(exc.value)
    row = text.count("\n", 0, text.index(line)) + 1  # the block's line in the file
    assert field in message and allowed in message, message
    assert value in message, message
    assert f"tiny.yaml:{row}" in message, message


def test_validate_exits_2_on_a_bad_block(data_dir: Path, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(tiny(data_dir, "disturbances:\n  comms: {loss: 1.0}\n"))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr()
    assert "disturbances.comms.loss" in err.err + err.out
    assert "Traceback" not in err.err
    path.write_text(tiny(data_dir, GOOD))  # negative control
    assert main(["validate", str(path)]) == 0
