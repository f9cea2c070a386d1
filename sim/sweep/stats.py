"""Statistics of a sweep's rows: Wilson intervals of rates and distributions of metrics."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

__all__ = ["Z95", "distribution", "wilson"]

#: Two-sided 95% normal quantile (Wilson intervals).
Z95 = 1.959963984540054


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a proportion ``k / n``.

    Parameters
    ----------
    k, n : int
        Successes and trials, ``0 <= k <= n``, ``n >= 1``.
    z : float
        Normal quantile (default: 95%).

    Returns
    -------
    (low, high) : tuple of float
        The interval, within [0, 1].
    """
    if n <= 0 or not 0 <= k <= n:
        raise ValueError(f"wilson needs 0 <= k <= n and n >= 1; got k = {k}, n = {n}")
    p, z2 = k / n, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def distribution(values: Iterable[float | None]) -> dict[str, Any]:
    """min, p5, median, p95 and max of the values that are not None.

    Returns
    -------
    dict
        ``n`` (values used), ``missing`` (None values) and the five figures (None when no
        value is there); percentiles interpolate linearly.
    """
    vals = list(values)
    x = np.array([v for v in vals if v is not None], float)
    out: dict[str, Any] = {"n": int(x.size), "missing": len(vals) - int(x.size)}
    if x.size:
        p5, med, p95 = np.percentile(x, [5.0, 50.0, 95.0])
        out.update(min=float(x.min()), p5=float(p5), median=float(med), p95=float(p95),
                   max=float(x.max()))
    else:
        out.update(min=None, p5=None, median=None, p95=None, max=None)
    return out
