"""The settling that ``rectform validate`` prints comes from the formation law's own paths
with the leaders moving, not from the initial error alone, and never reads 0 or inf s."""

from __future__ import annotations

import re
import warnings

from sim.cli import main
from sim.diagnose import speed
from sim.diagnose.prediction import SlowSettlingWarning
from sim.scenario import ScenarioWarning, loads

CHAIN = "in_neighbours: [[], [], [0, 1], [0, 1], [2, 3], [2, 3]]"
DENSE = "in_neighbours: [[], [], [0, 1], [0, 1], [0, 1], [0, 1]]"


def _settling(capsys, path) -> tuple[str, str]:
    assert main(["validate", str(path)]) == 0
    out, err = capsys.readouterr()
    return next(x for x in out.splitlines() if x.startswith("settling: ")), err


def _no_estimate_of_0_or_inf(line: str) -> None:
    assert not re.search(r"\b(inf|0) s\b", line.replace("at t = 0 s", ""))
    assert "in at most" not in line


def test_a_convoy_that_starts_in_formation_is_not_called_settled(data_dir, capsys):
    # the convoy starts in formation (error ~1e-16): from the initial error alone the linear
    # estimate said "at most 0 s"; the leaders' 45 degree turn raises the error, and the
    # chain of followers is still 0.3 off at the end (the run ends at 0.21, four times its
    # 0.05 limit)
    line, err = _settling(capsys, data_dir / "convoy_turn.yaml")
    _no_estimate_of_0_or_inf(line)
    # the initial error is round-off (its last digits follow the CPU's loops)
    assert re.search(r"formation error \d\.\d\de-1[5-7] at t = 0 s, rising to 0\.324 at "
                     r"t = 20 s; still 0\.304 at the end \(t = 40 s\), above 0\.05; covers "
                     r"the formation law alone with the leaders moving", line)
    assert "predicted not to settle: on the formation law's own paths the formation error " \
        "is still 0.304 at the end (t = 40 s), above 0.05 (expect.settle_tolerance)" in err


def test_a_convoy_given_time_to_settle_gets_no_warning(data_dir, tmp_path, capsys):
    # negative control: followers that sense the leaders, and time to close up after the turn
    text = (data_dir / "convoy_turn.yaml").read_text().replace(CHAIN, DENSE)
    path = tmp_path / "convoy.yaml"
    path.write_text(text.replace("duration: 40.0", "duration: 100.0"))
    line, err = _settling(capsys, path)
    assert "rising to 0.487 at t = 22.9 s; below 0.05 from t = 94 s to the end (100 s)" in line
    assert "settle" not in err


def test_a_mirror_start_has_no_initial_error_to_estimate_from(data_dir, capsys):
    # door_swap's followers start at each other's targets: the start fits the formation only
    # at scale 0, so the relative error is infinite there
    line, err = _settling(capsys, data_dir / "door_swap.yaml")
    _no_estimate_of_0_or_inf(line)
    assert "formation error undefined at t = 0 s (the start fits the formation only at " \
        "scale 0); still 0.227 at the end (t = 20 s)" in line
    assert "predicted settling time" not in err  # the linear estimate says nothing here


def test_the_flight_settle_time_is_where_the_error_stays_below_the_tolerance(data_dir):
    text = (data_dir / "convoy_turn.yaml").read_text().replace(CHAIN, DENSE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScenarioWarning)
        setup = loads(text.replace("duration: 40.0", "duration: 100.0"), "c.yaml").build()
    flight = speed.fly(setup)
    assert flight.settle_time is not None and 90 < flight.settle_time < 100
    assert flight.final_error < 0.05 < flight.peak_error
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        speed.warn_settling(flight, setup)
    short = loads(text, "c.yaml").build()
    flight = speed.fly(short)
    assert flight.settle_time is None and flight.final_error > 0.05
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        speed.warn_settling(flight, short)
    assert [type(w.message) for w in caught] == [SlowSettlingWarning]
