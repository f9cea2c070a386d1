"""rectform check-controller: the built-ins and the docs' example pass every check, and each
check fails on a controller made to break it (the negative controls)."""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest

import sim
from controllers.paper import NominalController
from controllers.protocol import Report
from sim.cli import main
from sim.compare.check import SCENARIO, check_controller
from sim.compare.errors import CompareError
from sim.scenario import loads


class Mutating(NominalController):
    """Writes into the observation it was given."""

    def step(self, obs):
        out = super().step(obs)
        obs.p[0] += 1e-9
        return out


class Unseeded(NominalController):
    """Adds noise from a generator nobody seeded."""

    def __init__(self, **kw) -> None:
        super().__init__(**kw)
        self._rng = np.random.default_rng()

    def step(self, obs):
        a, report = super().step(obs)
        return a + 1e-6 * self._rng.standard_normal(len(a)), report


class BadReport(NominalController):
    def step(self, obs):
        a, _ = super().step(obs)
        return a, Report(active=np.zeros(2, bool), counts={"hits": 0.5})


class BadCounts(NominalController):
    def step(self, obs):
        a, report = super().step(obs)
        return a, Report(active=report.active, counts={"hits": 0.5})


class BadMessage(NominalController):
    def broadcast(self):
        return {**super().broadcast(), "hello": np.zeros(2)}


class NotAController:
    pass


@pytest.fixture(autouse=True)
def module(monkeypatch):
    """The classes above as the module ``checkme`` (a target is ``checkme:Class``)."""
    mod = types.ModuleType("checkme")
    for cls in (Mutating, Unseeded, BadReport, BadCounts, BadMessage, NotAController):
        setattr(mod, cls.__name__, cls)
    monkeypatch.setitem(sys.modules, "checkme", mod)


@pytest.mark.parametrize("spec", ["paper", "cbf", "cbf:braking", "orca", "nominal",
                                  "controllers.examples.speed_cap:SpeedCap"])
def test_the_built_ins_and_the_example_pass_every_check(spec):
    findings = check_controller(spec, steps=60)
    assert [f.name for f in findings] == ["protocol", "observation", "deterministic"]
    assert all(f.passed for f in findings), findings


def test_the_default_scenario_brings_the_avoidance_into_play():
    # Otherwise the safety terms' code paths would go unchecked: some pair comes within
    # R_a, where the paper's barrier acts, in the steps checked.
    summary = sim.run(loads(SCENARIO.replace("duration: 2.0", "duration: 1.0"))).summary
    least = summary["min_clearance"]
    assert least["agents"]["controllers"] < 0.6 and least["obstacles"]["controllers"] < 0.6
    assert summary["contact_count"] == 0


@pytest.mark.parametrize(("spec", "failed", "words"), [
    ("checkme:Mutating", "observation", "step at t = 0.0000 s changed obs.p of its "
                                        "observation"),
    ("checkme:Unseeded", "deterministic", "call 2 (step) returned other bits the second "
                                          "time, at step[0]"),
    ("checkme:BadReport", "protocol", "Report.active is array([False, False]); allowed: "
                                      "(6,) bool"),
    ("checkme:BadCounts", "protocol", "Report.counts['hits'] is 0.5; allowed: an int"),
    ("checkme:BadMessage", "protocol", "broadcast()['hello'] must have shape (6,)"),
])
def test_each_check_fails_on_a_controller_made_to_break_it(spec, failed, words):
    findings = {f.name: f for f in check_controller(spec, steps=20)}
    assert not findings[failed].passed and words in findings[failed].detail, findings
    assert all(f.passed for name, f in findings.items() if name != failed), findings


def test_more_steps_than_the_replay_keeps_are_refused(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["check-controller", "nominal", "--steps", "10001"])
    assert stop.value.code == 2
    assert "argument --steps: got '10001'; allowed: an integer from 1 to 10,000" in (
        capsys.readouterr().err)


def test_the_command_prints_each_check_and_exits_1_on_a_failure(capsys):
    assert main(["check-controller", "nominal", "--steps", "20"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].startswith("ok: protocol: 20 steps")
    assert main(["check-controller", "checkme:Unseeded", "--steps", "20"]) == 1
    assert "FAILED: deterministic: call 2 (step)" in capsys.readouterr().out


@pytest.mark.parametrize(("spec", "words"), [
    ("lqr", "got 'lqr'"), ("checkme:NotAController", "not a subclass"),
    ("checkme:Missing", "checkme"), ("paper,cbf", "one controller")])
def test_what_names_no_controller_is_invalid_input(capsys, spec, words):
    with pytest.raises(CompareError, match=words):
        check_controller(spec)
    assert main(["check-controller", spec]) == 2
    assert words in capsys.readouterr().err
