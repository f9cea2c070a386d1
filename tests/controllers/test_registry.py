"""The registry of built-in kinds (controllers/registry.py): a kind added by one row of
``BUILTIN`` goes everywhere a controller goes (the scenario schema, validate, run, compare,
``--controls``, the failure causes, bench), and none of them imports a controller to know
the kinds; the disturbance stages are one table of the same kind
(sim/scenario/disturbances.py)."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
import typing
from pathlib import Path

import pytest

from controllers.registry import BUILTIN, TERMS, Kind, kinds, make_controller, row
from sim.certificates.runs import controls
from sim.pipeline.assemble import ARGS
from sim.scenario import ControllerSpec, ScenarioError, loads
from sim.scenario.disturbances import (
    EFFECTS,
    SLOTS,
    STAGES,
    Actuation,
    Comms,
    Disturbances,
    Fault,
    effects,
    stages,
)

#: A toy filter: the formation law alone, but an agent with a neighbour closer than R_a
#: brakes to rest within the step. Its kind is one row of BUILTIN, added in every process
#: (the pools' workers too) by the sitecustomize beside it.
TOY = '''
import numpy as np

from controllers.composite import CompositeController
from controllers.paper import NominalController
from controllers.protocol import Controller, Report


class Brake(Controller):
    def __init__(self, *, engine=CompositeController):
        self.law = NominalController(engine=engine)

    def reset(self, task):
        self.law.reset(task)
        self.R_a = task.gains.R_a

    def broadcast(self):
        return self.law.broadcast()

    def step(self, obs):
        a, report = self.law.step(obs)
        near = obs.near
        close = near.sd < self.R_a
        stop = np.zeros(len(a), bool)
        stop[near.i[close]] = stop[near.j[close]] = True
        a[stop] = -obs.v[stop] / obs.dt
        return a, Report(active=stop, counts={**report.counts, "braked": int(stop.sum())})
'''
ROW = ('BUILTIN["brake"] = Kind("toy_brake:Brake", "the formation law, braking near others", '
       'frozenset({"filter"}), unfiltered="nominal")')
SITE = f"from controllers.registry import BUILTIN, Kind\n{ROW}\n"


@pytest.fixture(scope="module")
def toy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder holding the toy class and the sitecustomize that adds its row."""
    d = tmp_path_factory.mktemp("toy")
    (d / "toy_brake.py").write_text(TOY)
    (d / "sitecustomize.py").write_text(SITE)
    return d


def _rectform(root: Path, toy: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(toy), str(root)])}
    code = f"import sys; from sim.cli import entry; sys.argv = ['rectform', *{args!r}]; entry()"
    return subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True,
                          text=True, timeout=540, env=env)


def test_the_schema_and_the_rows_agree():
    kind = ControllerSpec.model_fields["kind"].annotation
    assert typing.get_args(kind) == kinds() == (*BUILTIN, "python")
    for r in BUILTIN.values():
        assert r.terms <= set(TERMS)
        assert r.unfiltered is None or r.unfiltered in BUILTIN


def test_a_row_is_checked_when_it_is_written():
    with pytest.raises(ValueError, match="allowed: avoidance"):
        Kind("a.b:C", "x", frozenset({"teleport"}))
    with pytest.raises(ValueError, match="names the kind it filters"):
        Kind("a.b:C", "x", frozenset({"filter"}))
    with pytest.raises(ValueError, match="dynamics"):
        Kind("a.b:C", "x", dynamics=("unicycle",))
    with pytest.raises(ValueError, match="controller kind 'mpc'"):
        row("mpc")


def test_a_kind_whose_extra_is_missing_is_refused_naming_the_extra(monkeypatch):
    monkeypatch.setitem(BUILTIN, "absent", Kind("no_such_pkg.mod:C", "x", extra="absent",
                                                modules=("no_such_pkg",)))
    with pytest.raises(ValueError, match=r"optional extra 'absent'.*rectform\[absent\]"):
        make_controller("absent")


def test_negative_controls_follow_the_rows_terms(data_dir):
    sc = loads((data_dir / "compare_swap.yaml").read_text(), "compare_swap.yaml")
    labels = {k: [c.label for c in controls(sc.with_controller(k), "collision_free")]
              for k in ("paper", "cbf", "orca", "nominal")}
    assert labels == {"paper": ["gains.avoidance: false"], "cbf": ["controller.kind: nominal"],
                      "orca": ["controller.kind: nominal"], "nominal": []}
    # the braking barrier is a cbf: the nominal law is its negative control too
    braking = sc.with_controller("cbf", None, dict(BUILTIN["cbf"].variants["braking"]))
    assert [(c.label, c.kind) for c in controls(braking, "collision_free")] == [
        ("controller.kind: nominal", "nominal")]


@pytest.mark.slow
def test_a_toy_kind_added_by_one_row_goes_through_validate_run_compare_and_controls(
        root, data_dir, toy, tmp_path):
    scenario = tmp_path / "brake_swap.yaml"
    scenario.write_text((data_dir / "compare_swap.yaml").read_text().replace(
        "name: compare_swap", "name: brake_swap") + "controller: {kind: brake}\n")
    # without the row, the kind is refused naming the field and the registered kinds
    with pytest.raises(ScenarioError, match=r"controller\.kind"):
        loads(scenario.read_text(), str(scenario))

    res = _rectform(root, toy, "validate", str(scenario))
    assert res.returncode == 0, res.stderr

    out = tmp_path / "run"
    res = _rectform(root, toy, "run", str(scenario), "--no-video", "--no-progress",
                    "--controls", "--workers", "2", "--out", str(out))
    # the filter's negative control is the kind it filters; nominal touches, brake does not
    assert "certificate collision_free discriminates (scenario kept it 5/5; " \
           "controller.kind: nominal broke it" in res.stdout, res.stdout + res.stderr
    summary = json.loads((out / "brake_swap" / "summary.json").read_text())
    assert summary["controller"]["kind"] == "brake"
    assert summary["controller"]["class"] == "Brake"
    assert summary["contact_count"] == 0
    assert summary["certificates"]["collision_free"]["control"] == "controller.kind: nominal"

    res = _rectform(root, toy, "compare", str(scenario), "--controllers", "brake,nominal",
                    "--no-video", "--no-progress", "--workers", "2", "--out",
                    str(tmp_path / "compare"))
    assert res.returncode == 0, res.stderr
    data = json.loads((tmp_path / "compare" / "compare.json").read_text())
    assert data["controllers"]["brake"]["totals"]["contacts"] == 0
    assert data["controllers"]["nominal"]["totals"]["contacts"] >= 1


def test_every_disturbance_row_names_its_class_slot_and_effects():
    assert set(ARGS) == set(STAGES)
    for name, stage in STAGES.items():
        module, _, cls = stage.target.partition(":")
        assert isinstance(getattr(importlib.import_module(module), cls), type), name
        assert stage.slot in SLOTS and stage.effects <= set(EFFECTS), name


def test_effects_say_what_a_block_does_without_building_a_stage():
    assert effects(None, 0.01) == frozenset()
    saturated = Disturbances(actuation=Actuation(max_accel=2.0))
    assert stages(saturated, 0.01) == ["actuation.max_accel"]
    assert effects(saturated, 0.01) == {"bound"}
    # a latency below half a step rounds to none; a silent agent needs the network
    assert stages(Disturbances(comms=Comms(latency=0.004)), 0.01) == []
    silent = Disturbances(faults=[Fault(agent=0, at=1.0, kind="silent")])
    assert stages(silent, 0.01) == ["comms", "faults"]
    assert effects(silent, 0.01) == {"latency", "loss", "fault"}
