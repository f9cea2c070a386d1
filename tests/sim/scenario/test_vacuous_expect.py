"""Expectations that no run can fail are refused at validation, with the usual template."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.cli import main
from sim.scenario import ScenarioError, loads


def _with_expect(data_dir: Path, block: str, **replace: str) -> str:
    text = (data_dir / "tiny.yaml").read_text()
    for old, new in replace.items():
        text = text.replace(old, new)
    return text[:text.index("expect:")] + block + "\n"


@pytest.mark.parametrize(("block", "replace", "message"), [
    ("expect: {}", {}, "expect: got {}; allowed: at least one check (collision_free, "),
    ("expect:\n  settle_tolerance: 0.1", {},
     "expect: got {'settle_tolerance': 0.1}; allowed: at least one check"),
    ("expect:\n  contacts_at_least: 0", {},
     "expect.contacts_at_least: got 0; allowed: greater than or equal to 1"),
    ("expect:\n  links_lost_at_least: 0", {},
     "expect.links_lost_at_least: got 0; allowed: greater than or equal to 1"),
    ("expect:\n  settle_time_below: 1.0", {},
     "expect.settle_time_below: got 1.0; allowed: a time below timing.duration (1.0)"),
    ("expect:\n  settle_time_below: 5.0", {},
     "expect.settle_time_below: got 5.0; allowed: a time below timing.duration (1.0)"),
    ("expect:\n  no_stall: true\n  stall_window: 0.5", {"eps: 0.1": "eps: 0.1\n  avoidance: "
                                                        "false\n  maintenance: false"},
     "expect.no_stall: got true; allowed: false, or a barrier on"),
    ("expect:\n  no_stall: true", {},
     "expect.no_stall: got true; allowed: false, or a timing.duration (1.0) of at least two "
     "expect.stall_window (5.0)"),
    ("expect:\n  links_lost_at_least: 4", {},
     "expect.links_lost_at_least: got 4; allowed: at most the 3 maintained links"),
])
def test_vacuous_expectations_are_refused(data_dir, block, replace, message):
    text = _with_expect(data_dir, block, **replace)
    with pytest.raises(ScenarioError) as err:
        loads(text, "x.yaml").build()
    assert str(err.value).startswith("x.yaml:")
    assert message in str(err.value)


@pytest.mark.parametrize("block", [
    "expect:\n  settle_time_below: 0.9",
    "expect:\n  contacts_at_least: 1",
    "expect:\n  links_lost_at_least: 3",
    "expect:\n  no_stall: true\n  stall_window: 0.5",
])
def test_bounds_a_run_can_fail_are_kept(data_dir, block):
    # negative control: the same entries with a bound that can fail
    loads(_with_expect(data_dir, block), "x.yaml").build()


def test_a_vacuous_expectation_exits_2(tmp_path, data_dir, capsys):
    f = tmp_path / "vacuous.yaml"
    f.write_text(_with_expect(data_dir, "expect: {}"))
    assert main(["validate", str(f)]) == 2
    assert main(["run", str(f), "--no-video", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("expect: got {}; allowed: at least one check") == 2
