"""The pre-run speed check: the formation law alone, its peak speed and fastest entries at
R_a, and the warning when mu3 is below the bound those entries need (docs/paper.md §4)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from controllers.avoidance import mu3_bound
from sim.cli import main
from sim.diagnose import speed
from sim.pipeline.simulation import Simulation
from sim.scenario import ScenarioWarning, loads


def _quiet_build(text: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScenarioWarning)
        return loads(text, "door.yaml").build()


def test_the_door_swap_gets_a_speed_warning_from_validate(data_dir, capsys):
    assert main(["validate", str(data_dir / "door_swap.yaml")]) == 0
    out, err = capsys.readouterr()
    line = next(x for x in out.splitlines() if x.startswith("speed: "))
    assert "fastest entry at R_a = 0.6 m of agents: west_b and east_a at " in line
    assert "covers the formation law alone with the leaders moving" in line
    assert "predicted entry too fast for mu3: on the formation law's own paths west_b " \
        "meets agent east_a at R_a = 0.6 m at t = " in err
    assert "gains.mu3 is 5: collision-free is not guaranteed" in err


def test_the_warning_follows_the_bound(data_dir):
    text = (data_dir / "door_swap.yaml").read_text()
    flight = speed.fly(_quiet_build(text))
    e = flight.agents
    assert e is not None and (e.i, e.j) == (1, 2)
    assert e.mu3_needed == pytest.approx(float(mu3_bound(e.speed, 0.1, 0.6)))
    assert 5.0 < e.mu3_needed
    # negative controls: mu3 above what the entry needs, or the avoidance off
    for edit in (("mu3: 5.0", f"mu3: {e.mu3_needed * 1.01:.6g}"),
                 ("eps: 0.2}", "eps: 0.2, avoidance: false}")):
        setup = _quiet_build(text.replace(*edit))
        assert speed.messages(speed.fly(setup), setup) == []
    assert len(speed.messages(flight, _quiet_build(text))) == 1


def test_the_flight_is_the_run_of_the_formation_law_alone(data_dir):
    # the nominal controller is the formation law with no safety term; without obstacles
    # and with room enough that no pair touches, the run's peak speed is the flight's
    text = (data_dir / "door_swap.yaml").read_text()
    text = text.replace("[-4.0, -1.0, 0.0]", "[-4.0, -3.0, 0.0]").replace(
        "[4.0, 1.0, 0.0]", "[4.0, 3.0, 0.0]")
    text = text.split("obstacles:")[0] + "timing: {duration: 6.0, dt: 0.01, substeps: 10}\n" \
        "controller: {kind: nominal}\n"
    setup = _quiet_build(text)
    flight = speed.fly(setup)
    sim = Simulation(setup)
    peak = 0.0
    while not sim.done:
        peak = max(peak, float(np.abs(sim.step().v).max()))
    assert sim.result().summary["contact_count"] == 0
    assert flight.peak_speed == pytest.approx(peak, rel=0.02)



def test_four_carts_through_a_door_warn_for_each_other_and_for_the_jamb(data_dir, capsys):
    # a new user's door swap: the leaders drive straight across at the door jambs, the
    # followers cross the other way; both kinds of pair enter R_a faster than mu3 = 5 allows
    path = data_dir / "door_swap_four.yaml"
    flight = speed.fly(_quiet_build(path.read_text()))
    a, o = flight.agents, flight.obstacles
    assert a is not None and o is not None and 5.0 < min(a.mu3_needed, o.mu3_needed)
    assert main(["validate", str(path)]) == 0
    _, err = capsys.readouterr()
    assert f"west_a meets agent west_b at R_a = 0.6 m at t = {a.t:.3g} s, closing at " \
        f"{a.speed:.3g} m/s" in err and f"= {a.mu3_needed:.3g} (docs/paper.md §4)" in err
    assert f"west_a meets obstacle wall_north at R_a = 0.6 m at t = {o.t:.3g} s, closing " \
        f"at {o.speed:.3g} m/s" in err and f"= {o.mu3_needed:.3g} (docs/paper.md §4)" in err
    # negative control: a mu3 above what both entries need
    enough = 1.01 * max(a.mu3_needed, o.mu3_needed)
    text = path.read_text().replace("mu3: 5.0", f"mu3: {enough:.4g}")
    setup = _quiet_build(text)
    assert speed.messages(speed.fly(setup), setup) == []
