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


def test_validate_without_maintenance_reads_no_link_limit(root, capsys):
    # the maintenance term off: no link is held below R_m, so none limits the scale
    path = root / "scenarios" / "theorem2_connectivity_no_maintenance.yaml"
    assert main(["validate", str(path)]) == 0
    out, err = capsys.readouterr()
    assert "no link held below R_m: reached as predicted" in out and "warning" not in err


def test_validate_names_an_obstacle_on_the_predicted_formation(data_dir, tmp_path, capsys):
    # tests/data/hexagon.yaml drifts for 60 s: a post where agent a0 ends, about (14.8, 4.5)
    text = (data_dir / "hexagon.yaml").read_text().replace(
        "{centre: [20.0, 0.0], size: [1.0, 4.0], name: wall}",
        "{centre: [14.8, 4.5], size: [0.4, 0.4], name: post}")
    f = tmp_path / "post.yaml"
    f.write_text(text)
    assert main(["validate", str(f)]) == 0
    out, err = capsys.readouterr()
    assert "from obstacle post at the end: CANNOT FORM" in out
    assert "obstacle post (0)" in err and "agent-obstacle term" in err
    assert "two leaders, which pin the formation's place, rotation and scale" in err
    # negative control: the file's own wall, clear of where it ends
    assert main(["validate", str(data_dir / "hexagon.yaml")]) == 0
    out, err = capsys.readouterr()
    assert "(R_m = 6 m): reached as predicted" in out and "warning" not in err


def test_validate_prints_where_the_final_formation_stands(root, capsys):
    # leader_follower: the leaders' last waypoints (16.5, 3) and (15.75, 4.299) with beta a
    # unit hexagon: scale 1.5, rotation 0, centroid 1.5 to the left of leader 0's end
    assert main(["validate", str(root / "scenarios" / "leader_follower.yaml")]) == 0
    out, _ = capsys.readouterr()
    line = next(x for x in out.splitlines() if x.startswith("formation: "))
    assert "final formation at t = 60 s: centroid (15.00, 3.00) m, rotation 0.00 rad (0 deg), " \
        "scale 1.5 x beta; pinned by the two leaders' final references" in line
    # leaderless: the initial state sets it, and the line says so
    assert main(["validate", str(root / "scenarios" / "theorem1_swap.yaml")]) == 0
    out, _ = capsys.readouterr()
    assert "set by the initial state (no leaders: two leaders pin the place" in out


def test_every_printed_prediction_says_what_it_covers(root, capsys):
    assert main(["validate", str(root / "scenarios" / "leader_follower.yaml")]) == 0
    out, _ = capsys.readouterr()
    for kind, covers in (("predicted: ", "the linear law's final formation"),
                         ("settling: ", "the formation law alone with the leaders moving"),
                         ("speed: ", "the formation law alone with the leaders moving")):
        line = next(x for x in out.splitlines() if x.startswith(kind))
        assert f"; covers {covers}" in line and "not simulated" in line


def test_a_simulation_of_an_unreachable_formation_warns_and_records_it(root):
    setup = load(root / "scenarios" / "mirror_octagon_stall.yaml").build()
    with pytest.warns(UnreachableFormationWarning, match="a5 and a7"):
        sim = Simulation(dataclasses.replace(setup, duration=0.05))
    while not sim.done:
        sim.step()
    block = sim.result().summary["prediction"]
    assert block["reachable"] is False and block["least_pair"] == [5, 7]
    assert block["observed"]["final_error"] > 1


def test_a_grid_rotated_into_a_rack_names_the_rack_not_the_pillar_behind(data_dir, tmp_path,
                                                                          capsys):
    assert main(["validate", str(data_dir / "aisle_grid.yaml")]) == 0
    out, err = capsys.readouterr()
    assert "formation: " + str(data_dir / "aisle_grid.yaml") + ": final formation at t = " \
        "20 s: centroid (1.10, 0.00) m, rotation -0.96 rad (-55 deg), scale 1.09 x beta" in out
    assert "agent c4 (3) would stand at signed distance 0.0311 m from obstacle rack_south " \
        "(1), 0.569 m inside R_a = 0.6 m of it" in err
    assert "pillar" not in err
    assert "two leaders, which pin the formation's place, rotation and scale" in err
    # negative control: racks far enough apart for the rotated grid
    wide = tmp_path / "wide.yaml"
    wide.write_text((data_dir / "aisle_grid.yaml").read_text()
                    .replace("[0.0, 4.0]", "[0.0, 9.0]").replace("[0.0, -4.0]", "[0.0, -9.0]")
                    .replace("[-1.5, -5.0]", "[-1.5, -10.0]"))
    assert main(["validate", str(wide)]) == 0
    out, err = capsys.readouterr()
    assert "unreachable" not in err and "rack_south" not in err
