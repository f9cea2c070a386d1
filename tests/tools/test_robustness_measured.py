"""The measured latency margin: growth-rate fits, their zero crossing, and the crossing of
the shipped latency_margin scenario against the predicted sampled margin."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.scenario import load
from tools.robustness_measured import growth_rate, measure, zero_crossing


def test_growth_rate_fits_the_tail_of_an_exponential():
    t = np.linspace(0, 40, 401)
    beat = 1 + 0.3 * np.cos(1.7 * t)  # two modes beating
    dev = 3 * np.exp(-0.02 * t) * beat + 50 * np.exp(-1.0 * t)  # a fast transient first
    assert growth_rate(t, dev, 20.0) == pytest.approx(-0.02, abs=2e-3)
    assert growth_rate(t, dev, 0.0) < -0.03  # negative control: the transient biases it
    with pytest.raises(ValueError, match="fewer than 2"):
        growth_rate(t, dev, 41.0)
    with pytest.raises(ValueError, match="positive"):
        growth_rate(t, np.zeros_like(t), 0.0)


def test_zero_crossing_interpolates_the_first_sign_change():
    assert zero_crossing([0.4, 0.5, 0.6], [-0.02, 0.02, 0.05]) == pytest.approx(0.45)
    assert zero_crossing([0.4, 0.5], [-0.02, -0.01]) is None
    assert zero_crossing([0.4, 0.5], [0.01, 0.02]) == 0.4
    assert zero_crossing([0.1, 0.2, 0.3, 0.4], [-1, 1, -1, 1]) == pytest.approx(0.15)


@pytest.mark.slow
def test_measured_margin_lies_within_one_level_of_the_sampled_one(root):
    setup = load(root / "scenarios" / "robustness" / "latency_margin.yaml").build()
    m = measure(setup, [0.45, 0.50])
    assert m.rates[0] < 0 < m.rates[1]
    sampled = m.predicted["sampled"]
    assert sampled is not None and m.limit is not None
    assert abs(m.limit - sampled) <= 0.05
    assert math.isfinite(m.predicted["continuous"] or math.nan)
    with pytest.raises(ValueError, match="levels"):
        measure(setup, [-0.1])
    with pytest.raises(ValueError, match="allowed: latency, bias"):
        measure(setup, [0.1], "wind")


@pytest.mark.slow
def test_measured_bias_limit_lies_within_one_level_of_the_predicted_one(root):
    setup = load(root / "scenarios" / "robustness" / "latency_margin.yaml").build()
    m = measure(setup, [0.30, 0.35], "bias")
    assert m.rates[0] < 0 < m.rates[1]
    assert m.limit is not None and abs(m.limit - (m.predicted["common_bias"] or 0)) <= 0.05
