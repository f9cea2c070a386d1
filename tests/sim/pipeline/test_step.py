"""What a controller's ``step`` returns is checked before anything acts on it: a tuple of
``(n,)`` finite accelerations and a Report, or a SimulationError naming the controller."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.protocol import Report
from sim.pipeline.step import SimulationError, checked_control

REPORT = Report(active=np.zeros(3, bool))


def test_a_protocol_return_passes_as_complex_with_its_report():
    a, report = checked_control(0.5, (np.array([1, 2, 3]), REPORT), 3, "Mine")
    assert a.dtype == np.complex128 and a.tolist() == [1, 2, 3] and report is REPORT


@pytest.mark.parametrize("returned", [np.zeros(3, complex), (np.zeros(3, complex),),
                                      (np.zeros(3, complex), None), [np.zeros(3), REPORT],
                                      "x" * 10_000])
def test_anything_but_a_tuple_with_a_report_is_refused_naming_the_controller(returned):
    with pytest.raises(SimulationError, match=r"^Mine\.step returned .{1,60} at t = 0\.5000 s; "
                                              r"allowed: a tuple \(accelerations, Report\)$"):
        checked_control(0.5, returned, 3, "Mine")


@pytest.mark.parametrize(("a", "words"), [
    (np.zeros(2), r"shape \(2,\) and dtype float64 at t = 0\.5000 s; allowed: \(3,\) complex"),
    (np.array(["a", "b", "c"]), r"dtype <U1"),
    (np.array([0, np.nan, 0]), r"non-finite control at t = 0\.5000 s for agent 1")])
def test_accelerations_of_the_wrong_shape_type_or_not_finite_are_refused(a, words):
    with pytest.raises(SimulationError, match=words):
        checked_control(0.5, (a, REPORT), 3, "Mine")
