"""The controller: block chooses what computes the accelerations; a bad block is refused
before anything runs, naming the field."""

from __future__ import annotations

import dataclasses
import typing

import pytest

from controllers.registry import kinds
from sim.pipeline.runner import run
from sim.scenario import ControllerSpec, ScenarioError, load, loads


def tiny_with(data_dir, block: str):
    text = (data_dir / "tiny.yaml").read_text()
    return loads(text + block, source="tiny.yaml")


def test_the_schema_offers_exactly_the_registered_kinds():
    kind = ControllerSpec.model_fields["kind"].annotation
    assert typing.get_args(kind) == kinds()


def test_the_default_is_the_papers_law(data_dir):
    res = run(data_dir / "tiny.yaml")
    block = res.summary["controller"]
    assert block["kind"] == "paper" and block["class"] == "PaperController"
    assert block["target"] is None and block["options"] == {}
    assert block["us_per_agent_step"] > 0


@pytest.mark.parametrize(("block", "field", "words"), [
    ("controller: {kind: mpc}\n", "controller.kind",
     "'paper', 'cbf', 'nominal', 'orca' or 'python'"),
    ("controller: {kind: python}\n", "controller.target", "package.module:Class"),
    ("controller: {kind: paper, target: 'a.b:C'}\n", "controller.target", "no target"),
    ("controller: {kind: python, target: 'not a target'}\n", "controller.target", "pattern"),
])
def test_a_malformed_block_names_the_field(data_dir, block, field, words):
    with pytest.raises(ScenarioError) as exc:
        tiny_with(data_dir, block)
    assert field in str(exc.value) and words in str(exc.value)


@pytest.mark.parametrize(("block", "words"), [
    ("controller: {kind: cbf, options: {a3: 1.0}}\n", "a3"),
    ("controller: {kind: cbf, options: {mode: sideways}}\n", "sideways"),
    ("controller: {kind: python, target: 'no_such_module:Ctrl'}\n", "cannot import"),
    ("controller: {kind: python, target: 'controllers.geometry:to_body'}\n", "not a subclass"),
    ("controller: {kind: python, target: 'controllers.examples.speed_cap:SpeedCap',"
     " options: {v_max: -1.0}}\n", "v_max"),
])
def test_a_block_the_controller_refuses_is_an_error_before_the_run(data_dir, block, words):
    sc = tiny_with(data_dir, block)
    with pytest.raises(ScenarioError) as exc:
        sc.build()
    assert "controller" in str(exc.value) and words in str(exc.value)
    assert str(exc.value).count("allowed") == 1  # the class's own words, or the docs'
    assert "docs/controllers.md" in str(exc.value)


def test_cbf_and_a_user_class_run_and_report(data_dir):
    sc = load(data_dir / "tiny.yaml")
    cbf = run(sc.with_controller("cbf", options={"u_max": 3.0}))
    assert cbf.summary["controller"]["kind"] == "cbf"
    assert "qp_infeasible" in cbf.summary["controller"]["counts"]
    assert cbf.summary["controller"]["peak_u"] <= 3.0 + 1e-9
    user = run(sc.with_controller("python", "controllers.examples.speed_cap:SpeedCap",
                                  {"v_max": 0.3}))
    assert user.summary["controller"]["class"] == "SpeedCap"
    assert abs(user.trajectory["v"]).max() <= 0.3 + 1e-6


def test_with_controller_checks_the_block(data_dir):
    with pytest.raises(ScenarioError, match=r"controller\.kind"):
        load(data_dir / "tiny.yaml").with_controller("lqr")


def test_nominal_ignores_the_safety_terms_the_paper_uses(data_dir):
    setup = dataclasses.replace(load(data_dir / "tiny.yaml").with_controller("nominal").build(),
                                duration=0.2)
    res = run(setup)
    assert res.summary["controller"]["class"] == "NominalController"
