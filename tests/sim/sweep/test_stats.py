"""sim/batch/stats.py: Wilson intervals and distributions against hand values."""

from __future__ import annotations

import pytest

from sim.sweep import distribution, wilson


def test_wilson_and_distribution() -> None:
    assert wilson(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-5)
    assert wilson(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    assert wilson(20, 20) == pytest.approx((0.83887, 1.0), abs=1e-5)
    with pytest.raises(ValueError):
        wilson(3, 2)
    d = distribution([3.0, None, 1.0, 2.0])
    assert d["n"] == 3 and d["missing"] == 1 and d["median"] == 2.0 and d["min"] == 1.0
    assert distribution([None])["median"] is None
