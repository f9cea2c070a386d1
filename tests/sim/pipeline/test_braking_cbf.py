"""``controller: {kind: cbf, options: {barrier: braking}}`` in a run: on the long thin boxes
of docs/examples/long_boxes_crossing.yaml under an acceleration bound, the second-order
barrier collides and the braking barrier does not; a block without the bound it plans with,
or with a sensing radius too small for its speed limit, exits 2 naming the field."""

from __future__ import annotations

import pytest

from sim.batch.rows import run_seed
from sim.cli import main
from sim.pipeline.runner import run
from sim.scenario import loads

EXAMPLE = "docs/examples/long_boxes_crossing.yaml"
HOCBF = "{mode: decentralized, u_max: 2.0}"
BRAKING = "{mode: decentralized, barrier: braking, u_max: 2.0, v_max: 1.0, sensing_radius: auto}"


def _crossing(root, options: str, duration: float = 4.0):
    text = (root / EXAMPLE).read_text()
    text = text.replace("  options: {mode: centralized}", f"  options: {options}")
    return loads(text.replace("duration: 20.0", f"duration: {duration}"), EXAMPLE)


def test_the_braking_barrier_keeps_apart_the_boxes_the_hocbf_lets_collide(root):
    # both under the same bound |u| <= 2 m/s^2: the HOCBF's fixed rates cannot stop pairs
    # that enter its radius fast (negative control), the braking barrier plans with it
    hocbf = run(_crossing(root, HOCBF).build()).summary
    assert hocbf["contact_count"] >= 1
    braking = run(_crossing(root, BRAKING).build()).summary
    assert braking["contact_count"] == 0
    counts = braking["controller"]["counts"]
    assert counts["qp_braked"] == counts["qp_infeasible"]  # every infeasible QP braked
    assert braking["controller"]["maxima"]["qp_correction"] > 0  # the filter acted


def test_planning_with_half_the_bound_keeps_the_squeezed_group_qps_feasible(root):
    # drop 0 of the elongated sweep: four thin boxes stacked in a chain. Planning with each
    # agent's whole bound for every pair (brake_share 1, the negative control) leaves the
    # inner boxes owing full braking to two neighbours at once; with the default share
    # either agent alone can stop a pair at its barrier's edge
    path = "docs/examples/sweeps/elongated_boxes.yaml"
    seed = run_seed(11, 0)

    def counts(share: float) -> tuple[int, int, int]:
        s = run(loads((root / path).read_text(), path).with_controller(
            "cbf", None, {"barrier": "braking", "mode": "centralized", "u_max": 2.0,
                          "v_max": 1.0, "sensing_radius": "auto",
                          "brake_share": share}).build(seed=seed)).summary
        c = s["controller"]["counts"]
        return c["qp_infeasible"], c["qp_solved"], s["contact_count"]

    bad, solved, contacts = counts(1.0)
    assert bad > solved / 2 and contacts == 0
    bad, solved, contacts = counts(0.5)
    assert bad < solved / 10 and contacts == 0


def test_leaders_close_to_each_other_get_no_row_and_their_followers_theirs(root):
    # scenarios/leader_follower.yaml's two leaders are within the braking filter's radius of
    # each other from the first step: that pair is dropped (leaders do not filter), the
    # rest kept with their own closing speeds
    path = "scenarios/leader_follower.yaml"
    text = (root / path).read_text()
    scenario = loads(text.replace("duration: 60.0", "duration: 0.5"), path).with_controller(
        "cbf", None, {"barrier": "braking", "u_max": 2.0, "v_max": 1.0,
                      "sensing_radius": "auto"})
    summary = run(scenario.build()).summary
    assert summary["status"] == "completed" and summary["contact_count"] == 0


@pytest.mark.parametrize(("options", "words"), [
    ("{barrier: braking}", "controller.options: cbf option u_max = None: barrier: braking "
     "needs an acceleration bound"),
    ("{barrier: braking, u_max: 2.0, v_max: 1.0, sensing_radius: 0.3}",
     "sensing_radius = 0.3 m is too small for v_max = 1 m/s under barrier: braking"),
    ("{barrier: braking, u_max: 2.0, sensing_radius: auto}", "'auto' needs barrier: braking "
     "and v_max"),
    ("{barrier: braking, u_max: 0}", "cbf option u_max = 0: must be an acceleration > 0"),
    ("{sensing_radius: 0}", "cbf option sensing_radius = 0: must be a distance > 0 (m)"),
    ("{r_safe: -0.1}", "cbf option r_safe = -0.1: must be a distance >= 0 (m)"),
    ("{barier: braking}", "cbf options ['barier']: unknown option (known: a1, a2"),
])
def test_bad_braking_blocks_exit_2_naming_the_field(root, tmp_path, capsys, options, words):
    text = (root / EXAMPLE).read_text().replace("  options: {mode: centralized}",
                                               f"  options: {options}")
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    assert main(["validate", str(f)]) == 2
    assert words in capsys.readouterr().err
