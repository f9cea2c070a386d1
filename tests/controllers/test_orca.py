"""The orca controller (controllers/orca.py) on RVO2 through pyrvo: its velocities keep to
the half-planes ORCA reports, a head-on pair turns symmetrically, ORCA's state is written
over from the measured one every step, and a scenario it cannot run is refused naming why."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.composite import SafetyGains
from controllers.formation import FormationLaw
from controllers.orca import OrcaController, disc_radii
from controllers.protocol import Task
from sim.cli import main

pytest.importorskip("pyrvo")


def _orca(n: int, **options) -> OrcaController:
    law = FormationLaw.build(np.exp(2j * np.pi * np.arange(n) / n),
                             np.array([[i, (i + k) % n] for i in range(n) for k in (1, 2)]))
    ctrl = OrcaController(**options)
    gains = SafetyGains(r_a=0.1, R_a=0.6, mu1=1.0, mu3=5.0, r_m=4.5, R_m=6.0, mu2=0.1, mu4=1.0)
    ctrl.reset(Task(law, gains, np.full(n, 0.6), np.full(n, 0.3), dt=0.05))
    return ctrl


def _det(a: complex, b: complex) -> float:
    return a.real * b.imag - a.imag * b.real


def test_new_velocities_keep_to_every_reported_half_plane():
    rng = np.random.default_rng(3)
    ctrl = _orca(8, time_horizon=2.0)  # a horizon short enough for a feasible program
    p = 3.0 * np.exp(2j * np.pi * (np.arange(8) + 0.2 * rng.random(8)) / 8)  # apart
    v = 0.5 * (rng.standard_normal(8) + 1j * rng.standard_normal(8))
    pref = -p / np.abs(p)  # all heading for the centre
    out = ctrl.velocities(p, v, pref)
    lines = 0
    for i in range(8):
        for k in range(ctrl.sim.get_agent_num_orca_lines(i)):
            direction, point = ctrl.sim.get_agent_orca_line(i, k)  # pyrvo's order
            pt, d = complex(*point), complex(*direction)
            assert _det(d, pt - out[i]) <= 1e-5  # RVO2: left of the line is allowed
            lines += 1
    assert lines > 0  # the agents constrain each other
    assert np.abs(out - pref).max() > 1e-3  # and ORCA changed what they preferred


def test_a_head_on_pair_gets_mirrored_velocities():
    ctrl = _orca(3)  # the third far away, beyond every neighbour distance
    p = np.array([-2.0 + 0j, 2.0 + 0j, 100.0 + 100j])
    v = np.array([0.5 + 0j, -0.5 + 0j, 0j])
    out = ctrl.velocities(p, v, np.array([1.0 + 0j, -1.0 + 0j, 0j]))
    assert out[0] == pytest.approx(-out[1], abs=1e-6)
    assert abs(out[0].imag) > 1e-3  # they turn, to opposite sides


def test_orca_state_is_written_over_from_the_measured_one_every_step():
    ctrl = _orca(3)
    p = np.array([0.0 + 0j, 3.0 + 0j, 0.0 + 3j])
    v = np.array([0.4 + 0j, -0.4 + 0.1j, 0.1 - 0.4j])
    pref = np.array([1.0 + 0j, -1.0 + 0j, -1j])
    first = ctrl.velocities(p, v, pref)
    again = ctrl.velocities(p, v, pref)  # ORCA integrated in between: overwritten
    assert np.array_equal(first, again)
    got = ctrl.sim.get_agent_position(0)
    assert complex(got.x, got.y) == pytest.approx(p[0] + 0.05 * first[0])  # its own step
    ctrl.sim.do_step()  # negative control: without the overwrite, ORCA's state moves on
    moved = ctrl.sim.get_agent_position(0)
    assert complex(moved.x, moved.y) != pytest.approx(complex(got.x, got.y))


def test_discs_enclose_the_boxes():
    r = disc_radii(np.array([2.0]), np.array([0.15]), 0.1)
    assert r[0] == pytest.approx(np.hypot(2.0, 0.15) / 2 + 0.1)


@pytest.mark.parametrize(("options", "words"), [
    ("{max_neighbors: 0}", "max_neighbors = 0: must be an integer >= 1"),
    ("{max_neighbors: 2.5}", "max_neighbors = 2.5: must be an integer >= 1"),
    ("{time_horizon: -1.0}", "time_horizon = -1.0: must be a number > 0"),
    ("{time_horizon_obst: 0.0}", "time_horizon_obst = 0.0: must be a number > 0"),
    ("{neighbor_dist: 0}", "neighbor_dist = 0: must be a number > 0"),
    ("{max_speed: -1}", "max_speed = -1: must be a number > 0"),
    ("{radius_margin: -0.1}", "radius_margin = -0.1"),
    ("{horizon: 2.0}", "unknown option"),
])
def test_bad_orca_options_exit_2_naming_them(root, tmp_path, capsys, options, words):
    f = tmp_path / "bad.yaml"
    f.write_text((root / "tests/data/compare_swap.yaml").read_text()
                 + f"controller: {{kind: orca, options: {options}}}\n")
    assert main(["validate", str(f)]) == 2
    assert words in capsys.readouterr().err


def test_overlapping_discs_are_orca_inapplicable(root, tmp_path, capsys):
    # dense_swarm_30 drops its boxes close together: their discs overlap at the start
    text = (root / "docs/examples/dense_swarm_30.yaml").read_text()
    f = tmp_path / "dense.yaml"
    f.write_text(text.replace("  kind: cbf", "  kind: orca").replace(
        "  options: {mode: centralized}", "  options: {}"))
    assert main(["validate", str(f)]) == 2
    assert "orca_inapplicable: the discs of agents" in capsys.readouterr().err


def test_orca_without_its_extra_exits_2_naming_it(root, tmp_path, capsys, monkeypatch):
    import controllers.registry as registry
    real = registry.importlib.util.find_spec
    monkeypatch.setattr(registry.importlib.util, "find_spec",
                        lambda name, *a: None if name == "pyrvo" else real(name, *a))
    f = tmp_path / "orca.yaml"
    f.write_text((root / "tests/data/compare_swap.yaml").read_text()
                 + "controller: {kind: orca}\n")
    assert main(["validate", str(f)]) == 2
    assert "pip install 'rectform[orca]'" in capsys.readouterr().err
