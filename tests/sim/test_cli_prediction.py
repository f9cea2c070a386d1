"""rectform validate and run tell the user, before the run, when the predicted final
formation cannot be reached."""

from __future__ import annotations

import dataclasses

import pytest

from sim.cli import main
from sim.diagnose.prediction import UnreachableFormationWarning
from sim.pipeline.simulation import Simulation
from sim.scenario import load


def test_validate_flags_the_mirror_start_and_names_the_pair(root, capsys):
    assert main(["validate", str(root / "scenarios" / "mirror_octagon_stall.yaml")]) == 0
    out, err = capsys.readouterr()
    assert "CANNOT FORM" in out and "|w1| = 0.1492 (the boxes need 1.61)" in out
    assert "warning:" in err and "predicted formation unreachable" in err
    assert "agents a5 and a7" in err and "two leaders" in err


def test_validate_does_not_flag_the_swap(root, capsys):
    assert main(["validate", str(root / "scenarios" / "theorem1_swap.yaml")]) == 0
    out, err = capsys.readouterr()
    assert ": reached as predicted" in out
    assert "warning" not in err


def test_a_formation_reshaped_by_a_barrier_is_a_note_not_a_warning(root, capsys):
    # theorem2_connectivity: the links would pass R_m at the predicted scale, the
    # maintenance shrinks the formation (it then reaches it: final error 6e-4)
    assert main(["validate", str(root / "scenarios" / "theorem2_connectivity.yaml")]) == 0
    out, err = capsys.readouterr()
    assert ("the formation is reached at another scale: predicted |w1| = 3.8, the "
            "maintenance shrinks it: the links allow 3.74; expect |w1| in [") in out
    assert "warning" not in err


def test_a_simulation_of_an_unreachable_formation_warns_and_records_it(root):
    setup = load(root / "scenarios" / "mirror_octagon_stall.yaml").build()
    with pytest.warns(UnreachableFormationWarning, match="a5 and a7"):
        sim = Simulation(dataclasses.replace(setup, duration=0.05))
    while not sim.done:
        sim.step()
    block = sim.result().summary["prediction"]
    assert block["reachable"] is False and block["least_pair"] == [5, 7]
    assert block["observed"]["final_error"] > 1
