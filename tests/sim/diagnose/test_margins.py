"""The predicted latency margin and compass-bias limit of a scenario: printed by validate,
recorded in summary.json, and the warning for a latency beyond half the margin."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings

import pytest

from controllers.delay import DelayMargin
from sim.cli import main
from sim.diagnose import margins as margins_module
from sim.diagnose.margins import (
    LatencyMarginWarning,
    latency_message,
    margins,
    summary,
    warn_latency,
)
from sim.pipeline.simulation import Simulation
from sim.scenario import load


@pytest.fixture(scope="module")
def swap(root):
    return load(root / "scenarios" / "theorem1_swap.yaml").build()


def test_theorem1_swap_margin_is_the_independent_value(swap):
    """0.4896 s for the law of theorem1_swap (alpha = 1.2945, 1.5 x the bound)."""
    assert swap.law.alpha == pytest.approx(1.2945, abs=1e-4)
    m = margins(swap)
    assert m.delay is not None
    assert round(m.delay.continuous, 4) == 0.4896
    assert m.delay.steps == 47 and m.delay.sampled == pytest.approx(0.47)
    assert m.bias is not None and 0 < m.bias[0] < math.pi


def test_validate_prints_the_margins_only_when_asked(root, capsys):
    path = str(root / "scenarios" / "theorem1_swap.yaml")
    assert main(["validate", path]) == 0
    assert "latency margin" not in capsys.readouterr().out
    assert main(["validate", "--margins", path]) == 0
    out = capsys.readouterr().out
    assert "latency margin: continuous 0.4896 s" in out
    assert "latency margin: sampled 0.47 s (47 steps of dt = 0.01 s, 10 substeps" in out
    assert "compass misalignment" in out


def test_summary_records_the_margin_with_margins(swap, tmp_path):
    short = dataclasses.replace(swap, duration=0.03)
    sim = Simulation(short, margins=True)
    while not sim.done:
        sim.step()
    res = sim.result()
    block = res.summary["prediction"]["delay_margin"]
    assert block["continuous"] == pytest.approx(0.48956, abs=1e-5)
    assert block["sampled"] == pytest.approx(0.47) and block["steps"] == 47
    res.write(tmp_path)
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["prediction"]["delay_margin"]["sampled"] == pytest.approx(0.47)
    plain = Simulation(short)
    while not plain.done:
        plain.step()
    assert "delay_margin" not in plain.result().summary["prediction"]


def test_large_teams_are_skipped_with_a_reason(swap, monkeypatch):
    monkeypatch.setattr(margins_module, "MAX_AGENTS", 5)
    m = margins(swap)
    assert m.delay is None
    assert summary(m) == {"delay_margin": None, "misalignment": None,
                          "margins_skipped": "not computed above 5 agents (n = 6)"}


MARGIN = DelayMargin(0.4896, -0.835, 0.48, 48, 0.01, 10)


def test_latency_warning_beyond_half_the_margin():
    assert latency_message(0.0, MARGIN) is None
    assert latency_message(0.24, MARGIN) is None  # exactly half: no warning
    text = latency_message(0.3, MARGIN)
    assert text is not None and "0.48 s" in text and "0.3 s" in text
    assert "beyond the margin" not in text
    assert "beyond the margin" in (latency_message(0.5, MARGIN) or "")
    # without a sampled margin the continuous one counts
    continuous_only = dataclasses.replace(MARGIN, sampled=None, steps=None)
    assert latency_message(0.244, continuous_only) is None
    assert latency_message(0.25, continuous_only) is not None
    with pytest.warns(LatencyMarginWarning, match="half the predicted latency margin"):
        warn_latency(0.3, MARGIN)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warn_latency(0.1, MARGIN)


def _with_latency(root, tmp_path, latency: str):
    text = (root / "scenarios" / "theorem1_swap.yaml").read_text()
    path = tmp_path / "late.yaml"
    path.write_text(text + f"disturbances:\n  comms: {{latency: {latency}}}\n")
    return path


def test_a_fixed_latency_predicts_and_warns_without_asking(root, tmp_path, capsys):
    late = _with_latency(root, tmp_path, "0.3")
    assert main(["validate", str(late)]) == 0
    out, err = capsys.readouterr()
    assert "latency margin: sampled 0.47 s" in out
    assert "comms latency 0.3 s exceeds half the predicted latency margin 0.47 s" in err
    setup = load(late).build()
    with pytest.warns(LatencyMarginWarning):
        sim = Simulation(dataclasses.replace(setup, duration=0.02))
    while not sim.done:
        sim.step()
    assert sim.result().summary["prediction"]["delay_margin"]["steps"] == 47
    # within half the margin: predicted, not warned; drawn per message: not predicted
    assert main(["validate", str(_with_latency(root, tmp_path, "0.2"))]) == 0
    out, err = capsys.readouterr()
    assert "latency margin" in out and "exceeds" not in err
    assert main(["validate", str(_with_latency(root, tmp_path, "[0.3, 0.4]"))]) == 0
    out, err = capsys.readouterr()
    assert "latency margin" not in out and "exceeds" not in err


def test_a_law_and_timing_are_computed_once(swap, monkeypatch):
    calls = []
    real = margins_module.delay_margin
    monkeypatch.setattr(margins_module, "delay_margin",
                        lambda *a: calls.append(a) or real(*a))
    monkeypatch.setattr(margins_module, "_CACHE", {})
    first = margins(swap)
    assert margins(swap) is first and len(calls) == 1
    other = margins(dataclasses.replace(swap, dt=0.005))  # another timing: computed anew
    assert len(calls) == 2 and other.delay is not None and other.delay.steps != 47
