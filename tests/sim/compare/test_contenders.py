"""Contenders by name: a built-in kind with its named variants and ``key=value`` options
(``cbf:braking:centralized``), and a controller that cannot start from a run's start
(ORCA's discs overlapping), recorded as ``inapplicable`` instead of refusing the comparison."""

from __future__ import annotations

import contextlib
import io
import json

import pytest

from controllers.registry import BUILTIN
from sim.cli import main
from sim.compare.contenders import Contender, parse_controllers
from sim.scenario import load

BRAKING = BUILTIN["cbf"].variants["braking"]


def _cli(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return code, out.getvalue(), err.getvalue()


def test_variants_and_options_resolve_left_to_right(data_dir):
    sc = load(data_dir / "tiny.yaml")
    got = parse_controllers("cbf:braking:centralized,cbf:braking:u_max=3,cbf:centralized,"
                            "orca:max_neighbors=4", sc)
    assert got == [
        Contender("cbf:braking:centralized", "cbf", None, {**BRAKING, "mode": "centralized"}),
        Contender("cbf:braking:u_max=3", "cbf", None, {**BRAKING, "u_max": 3}),
        Contender("cbf:centralized", "cbf", None, {"mode": "centralized"}),
        Contender("orca:max_neighbors=4", "orca", None, {"max_neighbors": 4}),
    ]
    assert BRAKING["barrier"] == "braking" and BRAKING["sensing_radius"] == "auto"


def test_a_user_class_keeps_its_colon(data_dir):
    target = "controllers.examples.speed_cap:SpeedCap"
    (c,) = parse_controllers(target, load(data_dir / "tiny.yaml"))
    assert (c.label, c.kind, c.target) == ("SpeedCap", "python",
                                          "controllers.examples.speed_cap:SpeedCap")


def test_a_variant_runs_under_its_options(data_dir, tmp_path):
    code, out, err = _cli("compare", str(data_dir / "tiny.yaml"), "--controllers",
                          "paper,cbf:braking", "--no-video", "--no-progress", "--workers", "1",
                          "--out", str(tmp_path))
    assert code == 0, err
    entry = json.loads((tmp_path / "compare.json").read_text())["controllers"]["cbf:braking"]
    assert entry["controller"] == {"kind": "cbf", "target": None, "options": BRAKING}
    assert entry["statuses"] == {"completed": 1}
    assert "cbf:braking" in out


@pytest.mark.parametrize("runs", [None, "2"])
def test_overlapping_discs_are_recorded_as_inapplicable_not_refused(data_dir, tmp_path, runs):
    # a 2 m margin makes the three boxes' discs overlap on their 2 m ring
    more = [] if runs is None else ["--runs", runs]
    code, out, err = _cli("compare", str(data_dir / "tiny.yaml"), "--controllers",
                          "paper,orca:radius_margin=2.0,orca", "--no-video", "--no-progress",
                          "--workers", "1", "--out", str(tmp_path), *more)
    assert code == 0, err
    data = json.loads((tmp_path / "compare.json").read_text())
    n = 1 if runs is None else 2
    bad = data["controllers"]["orca:radius_margin=2.0"]
    assert bad["statuses"] == {"inapplicable": n}
    assert all("orca_inapplicable: the discs of agents" in r["reason"] for r in bad["rows"])
    assert bad["rates"]["collision_free"]["count"] == 0
    assert data["controllers"]["orca"]["statuses"] == {"completed": n}  # the fixed case
    assert f"inapplicable {n}/{n}" in out and data["problems"] == []


def test_an_inapplicable_reference_fails_the_comparison(data_dir, tmp_path):
    code, _, err = _cli("compare", str(data_dir / "tiny.yaml"), "--controllers",
                        "orca:radius_margin=2.0,paper", "--no-video", "--no-progress",
                        "--workers", "1", "--out", str(tmp_path))
    assert code == 1 and "inapplicable: " in err


def test_no_contender_that_can_start_exits_2(data_dir, tmp_path):
    code, _, err = _cli("compare", str(data_dir / "tiny.yaml"), "--controllers",
                        "orca:radius_margin=2.0", "--out", str(tmp_path))
    assert code == 2 and "can start from run 0" in err


def test_a_sweep_row_of_a_start_the_controller_cannot_run_is_inapplicable():
    from sim.batch.task import guarded_row
    from sim.scenario import INAPPLICABLE, Issue, ScenarioError

    def refused(code: str):
        def body():
            raise ScenarioError(Issue("x.yaml", 3, "controller.options", "no", code))
        return body

    assert guarded_row(0, 1, refused(INAPPLICABLE))["status"] == "inapplicable"
    assert guarded_row(0, 1, refused("controller"))["status"] == "invalid"  # the control


def test_compare_help_names_every_built_in_kind_and_a_variant(capsys):
    with pytest.raises(SystemExit):
        main(["compare", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert all(kind in text for kind in BUILTIN)
    assert "cbf:braking" in text and "braking" in BUILTIN["cbf"].variants
