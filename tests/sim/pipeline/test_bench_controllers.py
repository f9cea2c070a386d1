"""rectform bench's controllers side by side: every built-in controller timed at each size in
one run (what the figures are made of, not how fast they are: no test times anything)."""

from __future__ import annotations

import json

import pytest

from sim.cli import main
from sim.pipeline.bench import controllers, measure_controllers


def test_bench_json_has_every_controller_at_each_size(capsys):
    assert main(["bench", "--sizes", "10", "--steps", "2", "--stage-sizes",
                 "--controller-sizes", "40", "50",
                 "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["controllers"]
    assert [r["n"] for r in rows] == [40, 50]
    for r in rows:
        for name in ("paper", "paper_numba", "nominal", "nominal_numba", "cbf", "cbf_numba",
                     "observe", "observe_numba"):
            assert r[name] > 0, (r["n"], name)


def test_bench_prints_the_side_by_side_table(capsys):
    assert main(["bench", "--sizes", "10", "--steps", "2", "--stage-sizes",
                 "--controller-sizes", "40"]) == 0
    out = capsys.readouterr().out
    head = next(line for line in out.splitlines() if line.split()[:3] == ["N", "observe",
                                                                          "obs_numba"])
    for name in ("paper", "nominal", "cbf"):
        assert name in head.split()


def test_no_controller_sizes_no_table(capsys):
    assert main(["bench", "--sizes", "10", "--steps", "2", "--stage-sizes",
                 "--controller-sizes", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["controllers"] == []


@pytest.mark.parametrize(("option", "value", "allowed"), [
    ("--sizes", "0", "from 3 to 1,000,000"), ("--sizes", "2", "from 3 to 1,000,000"),
    ("--sizes", "ten", "from 3 to 1,000,000"), ("--sizes", "1000000000", "from 3 to 1,000,000"),
    ("--steps", "0", "from 1 to 1,000,000"), ("--steps", "-3", "from 1 to 1,000,000"),
    ("--controller-sizes", "1", "from 3 to 1,000,000"),
    ("--stage-sizes", "-5", "from 3 to 1,000,000")])
def test_a_size_or_step_count_out_of_range_is_refused_naming_it(capsys, option, value,
                                                                  allowed):
    with pytest.raises(SystemExit) as stop:
        main(["bench", "--sizes", "10", "--controller-sizes", "--stage-sizes", option, value])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {option}: got '{value}'; allowed: an integer {allowed}" in err
    assert "Traceback" not in err


def test_the_smallest_ring_allowed_runs(capsys):
    assert main(["bench", "--sizes", "3", "--steps", "1", "--controller-sizes",
                 "--stage-sizes", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["sizes"][0]["n"] == 3


def test_the_centralized_filter_is_left_out_above_its_size():
    from sim.pipeline.bench import _available  # daqp is a test dependency
    largest = controllers()["cbf_central"].max_n
    assert largest == 100
    assert "cbf_central" in _available(largest)
    assert "cbf_central" not in _available(largest + 1)
    assert set(_available()) == set(controllers())


def test_the_filter_acts_on_the_bench_grid():
    # The scattered velocities must make the CBF solve QPs, or its column times nothing.
    r = measure_controllers(10, steps=20, repeats=1, kinds=("cbf",))
    assert r["cbf_qps"] > 0


def test_bench_stage_table_has_every_stage_and_growth(capsys):
    assert main(["bench", "--sizes", "10", "--steps", "2", "--controller-sizes",
                 "--stage-sizes", "60", "120"]) == 0
    out = capsys.readouterr().out
    for stage in ("build", "validate", "prediction", "step", "audit", "render"):
        assert stage in out
    assert "growth exponent 60 -> 120: build" in out


def _row(n: int, bare: float, step: float) -> dict:
    """A row of measure_stages: every stage ``step`` seconds, bare pymunk ``bare``."""
    from sim.pipeline.bench import BUILD_STAGES, STEP_STAGES
    stages = {k: step for k in (*BUILD_STAGES, *STEP_STAGES)}
    return {"n": n, "steps": 3, "sigma_3": 1.0, "bare_pymunk": bare, **stages,
            "ratio": {k: step / bare for k in stages}}


def test_stage_table_shows_growth_relative_to_bare_pymunk_only_when_it_is_superlinear(capsys):
    from sim.pipeline.bench import growth, print_stages
    # bare pymunk x 100**1.3 from 1,000 to 100,000 agents, every stage x 100**1.4
    a, b = _row(1000, 1.0, 2.0), _row(100000, 100**1.3, 2.0 * 100**1.4)
    assert growth(a, b, "step") == pytest.approx(1.4)
    assert growth(a, b, "step", ratio=True) == pytest.approx(0.1)
    print_stages([a, b])
    out = capsys.readouterr().out
    assert "growth exponent 1000 -> 100000: build 1.40" in out and "bare 1.30" in out
    assert "relative to it" in out and "step +0.10, audit +0.10, render +0.10" in out
    # bare pymunk linear: no relative line
    print_stages([a, _row(100000, 100.0, 2.0 * 100**1.4)])
    assert "relative to it" not in capsys.readouterr().out
