"""The parts of a comparison that need no run: the exit rule, the contenders, the panes."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from sim.compare.contenders import Contender, parse_controllers
from sim.compare.errors import CompareError
from sim.compare.metrics import exit_rule
from sim.scenario import load


def _row(status: str = "completed", passed: bool = True) -> dict[str, Any]:
    return {"index": 0, "seed": 1, "status": status, "passed": passed,
            "reason": None if passed else "expectation collision_free failed"}


def _data(**rows: dict[str, Any]) -> dict[str, Any]:
    return {"controllers": {label: {"rows": [r]} for label, r in rows.items()}}


def test_a_comparison_holds_when_only_other_controllers_break_the_promises():
    assert exit_rule(_data(paper=_row(), nominal=_row(passed=False))) == []


def test_it_fails_when_the_reference_breaks_them():
    (why,) = exit_rule(_data(paper=_row(passed=False), cbf=_row()))
    assert why.startswith("paper run 0 (seed 1), the reference: expectation")
    # whichever is listed first is the reference
    (why,) = exit_rule(_data(nominal=_row(passed=False), paper=_row()))
    assert why.startswith("nominal run 0")


@pytest.mark.parametrize("status", ["diverged", "error", "invalid", "crashed"])
def test_it_fails_when_any_run_did_not_complete(status):
    (why,) = exit_rule(_data(paper=_row(), nominal=_row(status, passed=False)))
    assert why.startswith(f"nominal run 0 (seed 1): {status}")


def test_scenario_stands_for_the_file_s_own_block(tmp_path, data_dir):
    f = tmp_path / "with_block.yaml"
    f.write_text((data_dir / "tiny.yaml").read_text()
                 + "controller: {kind: cbf, options: {u_max: 3.0}}\n")
    paper, own = parse_controllers("paper, scenario", load(f))
    assert paper == Contender("paper", "paper")
    assert own == Contender("scenario", "cbf", None, {"u_max": 3.0})
    assert own.title == "scenario (u_max=3.0)"


def test_options_the_controller_refuses_are_named(tmp_path, data_dir):
    f = tmp_path / "bad_option.yaml"
    f.write_text((data_dir / "tiny.yaml").read_text()
                 + "controller: {kind: cbf, options: {a3: 1.0}}\n")
    with pytest.raises(CompareError, match=r"scenario: .*a3"):
        parse_controllers("scenario", load(f))


def test_every_pane_has_the_same_camera_and_its_own_title(data_dir):
    from sim.compare.video import _panes

    setup = load(data_dir / "tiny.yaml").build()
    t = np.array([0.0, 0.5])
    far = setup.p0 + 40.0  # one run wanders off: the shared view must hold it too
    trajs = [{"t": t, "p": np.stack([setup.p0, p1])} for p1 in (setup.p0, far)]
    camera, panes = _panes(setup, ["paper", "cbf"], trajs, (320, 192))
    a, b = (p.renderer for p in panes)
    assert a.camera is b.camera is camera  # one camera object, moved once per frame
    assert a.scene.bounds == b.scene.bounds == camera.bounds
    assert a.scene.bounds[2] > float(far.real.max())
    assert (a.scene.name, b.scene.name) == ("paper", "cbf")
    for p in panes:
        p.renderer.close()


def test_the_camera_can_be_chosen_for_every_pane_at_once(data_dir):
    from sim.compare.video import _panes

    setup = load(data_dir / "tiny.yaml").build()
    trajs = [{"t": np.zeros(1), "p": setup.p0[None]}] * 2
    camera, panes = _panes(setup, ["a", "b"], trajs, (320, 192), "follow")
    assert camera.mode == "follow" and all(p.renderer.camera is camera for p in panes)
    for p in panes:
        p.renderer.close()
