"""rectform compare: the same scenario and seeds under several controllers, one table, one
compare.json, one plot and one side-by-side video."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sim.cli import main
from sim.compare.metrics import EXTRA_KEYS
from sim.sweep import ROW_KEYS, run_seed, wilson

SPEED_CAP = "controllers.examples.speed_cap:SpeedCap"
PANE = (320, 192)


def _cli(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def swap(data_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """theorem1_swap's first 2 s under the three built-ins and the docs' user class."""
    out = tmp_path_factory.mktemp("compare")
    code, stdout, stderr = _cli(
        "compare", str(data_dir / "compare_swap.yaml"), "--controllers",
        f"paper,cbf,nominal,{SPEED_CAP}", "--out", str(out), "--workers", "2",
        "--size", f"{PANE[0]}x{PANE[1]}", "--no-progress")
    data = json.loads((out / "compare.json").read_text())
    return {"code": code, "stdout": stdout, "stderr": stderr, "out": out, "data": data}


def test_exit_0_with_a_table_line_per_controller(swap):
    assert swap["code"] == 0, swap["stderr"]
    lines = swap["stdout"].splitlines()
    assert lines[1].split()[:3] == ["controller", "collision-free", "contacts"]
    assert [line.split()[0] for line in lines[2:6]] == ["paper", "cbf", "nominal", "SpeedCap"]


def test_nominal_collides_where_paper_and_cbf_do_not(swap):
    c = swap["data"]["controllers"]
    assert c["nominal"]["totals"]["contacts"] >= 1  # the negative control
    assert c["nominal"]["rates"]["collision_free"]["count"] == 0
    assert c["nominal"]["least_clearance"] <= 0.0
    for name in ("paper", "cbf"):
        assert c[name]["totals"]["contacts"] == 0, name
        assert c[name]["rates"]["collision_free"]["count"] == 1, name
        assert c[name]["least_clearance"] > 0.1, name  # r_a
    # the nominal run breaks the scenario's promise, but it is not the reference
    assert c["nominal"]["rates"]["passed"]["count"] == 0
    assert swap["data"]["reference"] == "paper" and swap["data"]["problems"] == []


def test_the_user_class_of_the_docs_runs_through_compare(swap):
    entry = swap["data"]["controllers"]["SpeedCap"]
    assert entry["controller"] == {"kind": "python", "target": SPEED_CAP, "options": {}}
    (row,) = entry["rows"]
    assert row["status"] == "completed"
    assert "capped" in row["counts"]  # its own report reached the summary
    assert row["us_per_agent_step"] > 0


def test_every_controller_ran_on_the_same_seed(swap):
    data = swap["data"]
    assert data["runs"] == 1 and data["seeds"] == [7] and data["seed_rule"] is None
    assert {e["rows"][0]["seed"] for e in data["controllers"].values()} == {7}


def test_compare_json_has_its_keys_and_wilson_intervals(swap):
    data = swap["data"]
    assert {"scenario", "source", "seed", "runs", "seeds", "reference", "controllers",
            "problems", "files", "video", "formation_tolerance", "audit_radius"} <= set(data)
    for label, e in data["controllers"].items():
        assert {"controller", "runs", "statuses", "rates", "totals", "least_clearance",
                "peak_u", "distributions", "rows"} <= set(e), label
        for name, r in e["rates"].items():
            assert r["ci95"] == pytest.approx(list(wilson(r["count"], r["runs"]))), name
        for row in e["rows"]:
            assert set(ROW_KEYS) | set(EXTRA_KEYS) <= set(row), label
            assert "series" not in row and "trajectory" not in row
    assert data["controllers"]["cbf"]["totals"]["qp_infeasible"] == 0
    assert data["controllers"]["paper"]["totals"]["qp_infeasible"] is None  # it solves no QP
    assert data["controllers"]["paper"]["peak_u"] > data["controllers"]["cbf"]["peak_u"]


def test_the_video_has_a_titled_pane_per_controller(swap):
    import imageio.v3 as iio

    frames = iio.imread(swap["out"] / "compare.mp4")
    w, h = PANE
    assert frames.shape == (60, h, 4 * w, 3)  # 2 s at 30 fps, four panes
    last = frames[-1].astype(int)
    panes = [last[:, k * w:(k + 1) * w] for k in range(4)]
    titles = [p[2:h // 10, 2:w // 3] for p in panes]
    for t in titles:
        assert (t.max(axis=2) < 110).sum() > 20  # dark title text on the HUD panel
    for a in range(4):
        for b in range(a + 1, 4):
            assert np.abs(titles[a] - titles[b]).max() > 100, (a, b)  # each its own title
            assert np.abs(panes[a] - panes[b]).mean() > 0.5, (a, b)  # and its own run
    poster = iio.imread(swap["out"] / "compare.poster.png")
    assert poster.shape == (h, 4 * w, 3)
    assert swap["data"]["video"] == {"panes": ["paper", "cbf", "nominal", "SpeedCap"],
                                     "pane_size": [w, h]}


def test_the_plot_is_written(swap):
    import imageio.v3 as iio

    assert iio.imread(swap["out"] / "compare.png").ndim == 3
    assert swap["data"]["files"]["plot"] == str(swap["out"] / "compare.png")
    assert "video_plot" not in swap["data"]["files"]  # the video is beside the plot


def test_a_video_elsewhere_gets_the_plot_beside_it(data_dir, tmp_path):
    import imageio.v3 as iio

    mp4 = tmp_path / "media" / "swap.mp4"
    mp4.parent.mkdir()
    code, _, err = _cli("compare", str(data_dir / "compare_swap.yaml"), "--controllers",
                        "paper,nominal", "--out", str(tmp_path / "out"), "--video", str(mp4),
                        "--size", "320x192", "--no-progress")
    assert code == 0, err
    files = json.loads((tmp_path / "out" / "compare.json").read_text())["files"]
    assert files["video"] == str(mp4) and files["video_plot"] == str(mp4.with_suffix(".png"))
    assert (iio.imread(mp4.with_suffix(".png")) == iio.imread(tmp_path / "out"
                                                              / "compare.png")).all()


@pytest.mark.parametrize(("value", "says"), [
    ("paper,bogus", "--controllers: got 'bogus'; allowed: paper, cbf, nominal, orca (each "
                    "optionally followed by :VARIANT or :key=value words), scenario or "
                    "package.module:Class"),
    ("paper,cbf:fast", "cbf:fast: cbf has no variant 'fast'; its variants: braking, "
                       "centralized, decentralized, hocbf, or an option as key=value"),
    ("paper:braking", "paper has no variant 'braking'; it has no variants"),
    ("cbf:hocbf:braking", "hocbf and braking set barrier differently; give one"),
    ("cbf:barrier=braking", "cbf:barrier=braking: cbf option u_max = None: barrier: braking "
                            "needs an acceleration bound"),
    ("cbf:braking:v_max=1:sensing_radius=0.2", "sensing_radius = 0.2 m is too small for "
                                               "v_max = 1 m/s"),
    ("orca:max_neighbors=0", "orca option max_neighbors = 0: must be an integer >= 1"),
    ("cbf:u_max=[", "option 'u_max=[': the value is not a YAML scalar"),
    ("paper,,cbf", "allowed: a comma-separated list of paper, cbf, nominal"),
    ("cbf,cbf", "cbf listed twice"),
    ("nosuch.module:Ctrl", "cannot import 'nosuch.module'"),
    ("controllers.protocol:Task", "is not a subclass of controllers.protocol.Controller"),
])
def test_bad_controllers_exit_2_naming_what_is_allowed(data_dir, tmp_path, value, says):
    code, _, err = _cli("compare", str(data_dir / "compare_swap.yaml"), "--controllers", value,
                        "--out", str(tmp_path))
    assert code == 2 and says in err, err
    assert not (tmp_path / "compare.json").exists()


def test_bad_input_exits_2(data_dir, tmp_path):
    code, _, err = _cli("compare", str(tmp_path / "missing.yaml"))
    assert code == 2 and "cannot read the file" in err
    code, _, err = _cli("compare", str(data_dir / "tiny.yaml"), "--runs", "0")
    assert code == 2 and "--runs: got 0" in err
    code, _, err = _cli("compare", str(data_dir / "tiny.yaml"), "--runs", "1000000000")
    assert code == 2 and "allowed: an integer from 1 to 1,000,000" in err
    code, _, err = _cli("compare", str(data_dir / "tiny.yaml"), "--size", "330x192")
    assert code == 2 and "multiples of 16" in err
    with pytest.raises(SystemExit) as exc:  # argparse's choices: its usage message
        _cli("compare", str(data_dir / "tiny.yaml"), "--camera", "wide")
    assert exc.value.code == 2


def test_ctrl_c_exits_130_and_writes_nothing(data_dir, tmp_path, monkeypatch):
    import sim.compare.api

    def interrupted(*args: Any, **kwargs: Any) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(sim.compare.api, "run_jobs", interrupted)
    code, _, err = _cli("compare", str(data_dir / "tiny.yaml"), "--out", str(tmp_path))
    assert code == 130 and "interrupted" in err
    assert not list(tmp_path.iterdir())


def test_runs_use_the_sweep_seeds_with_wilson_intervals(data_dir, tmp_path):
    code, out, err = _cli("compare", str(data_dir / "tiny.yaml"), "--controllers",
                          "paper,nominal", "--runs", "3", "--workers", "2", "--out",
                          str(tmp_path), "--no-video", "--no-progress")
    assert code == 0, err
    data = json.loads((tmp_path / "compare.json").read_text())
    seeds = [run_seed(3, k) for k in range(3)]
    assert data["seeds"] == seeds and data["files"]["video"] is None and data["video"] is None
    for e in data["controllers"].values():
        assert [r["seed"] for r in e["rows"]] == seeds
        assert [r["index"] for r in e["rows"]] == [0, 1, 2]
        r = e["rates"]["collision_free"]
        assert r["runs"] == 3 and r["ci95"] == pytest.approx(list(wilson(r["count"], 3)))
    assert "3 runs per controller" in out
    assert (tmp_path / "compare.png").exists() and not (tmp_path / "compare.mp4").exists()


@pytest.mark.slow
def test_full_theorem1_swap_nominal_collides_cbf_does_not(root, tmp_path):
    code, _, err = _cli("compare", str(root / "scenarios" / "theorem1_swap.yaml"), "--out",
                        str(tmp_path), "--no-video", "--no-progress")
    assert code == 0, err  # the reference, paper, keeps every promise of the file
    c = json.loads((tmp_path / "compare.json").read_text())["controllers"]
    assert c["nominal"]["totals"]["contacts"] >= 1
    assert c["cbf"]["totals"]["contacts"] == 0
