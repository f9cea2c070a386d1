"""The predicted settling time from the slowest mode of the linear loop (docs/paper.md §3)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from controllers.spectrum import settling_rate
from sim.diagnose.prediction import SlowSettlingWarning, predict, settling, warn_settling
from sim.scenario import load

SWAP = Path(__file__).parents[3] / "scenarios" / "theorem1_swap.yaml"


def test_settle_time_from_the_slowest_mode_and_its_warning():
    setup = load(SWAP).build()
    pred = predict(setup)
    law = setup.law
    assert pred.sigma_low == law.spectrum.sigma_low
    assert pred.decay_rate == min(settling_rate(law.alpha, law.spectrum.sigma_low),
                                  settling_rate(law.alpha, law.spectrum.sigma_max))
    t = pred.settle_time(0.05)
    assert t == pytest.approx(np.log(pred.initial_error / 0.05) / pred.decay_rate)
    block = settling(pred, 0.05, 10.0)
    assert block["settle_time"] == t and block["exceeds_duration"] is (t > 10.0)
    with pytest.warns(SlowSettlingWarning, match=f"predicted settling time {t:.3g} s exceeds "
                      "the duration 10 s"):
        warn_settling(pred, 0.05, 10.0)
    with warnings.catch_warnings():  # negative control: long enough
        warnings.simplefilter("error")
        warn_settling(pred, 0.05, t + 1.0)
    assert pred.settle_time(2 * pred.initial_error) == 0.0  # starts settled


def test_no_linear_estimate_from_a_start_at_scale_0(data_dir):
    # door_swap's followers start at each other's targets: the start fits the formation
    # only at scale 0, its relative error is infinite, and the linear estimate says nothing
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pred = predict(load(data_dir / "door_swap.yaml").build())
    assert pred.initial_error == np.inf and pred.settle_time(0.05) == np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warn_settling(pred, 0.05, 20.0)
