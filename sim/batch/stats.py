"""Statistics of a batch's rows: Wilson intervals of rates, distributions of metrics, and
equal-count (quantile) bins of a drawn parameter."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

__all__ = ["Z95", "distribution", "proportion", "quantile_bins", "wilson"]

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


def proportion(k: int, n: int) -> dict[str, Any]:
    """A rate as ``sweep.json`` holds it.

    Returns
    -------
    dict
        ``count`` (k), ``runs`` (n), ``rate`` (k / n) and ``ci95`` (:func:`wilson`, as a
        list); ``rate`` and ``ci95`` are None when ``n == 0``.
    """
    if n == 0:
        return {"count": 0, "runs": 0, "rate": None, "ci95": None}
    lo, hi = wilson(k, n)
    return {"count": k, "runs": n, "rate": k / n, "ci95": [lo, hi]}


def quantile_bins(values: Sequence[float], bins: int) -> list[list[int]]:
    """Split values into at most ``bins`` bins of nearly equal counts, by rank.

    With the ``n`` values sorted (ties by position), bin ``b`` ends before rank
    ``(b + 1) * n // bins``, moved up past values equal to the last one it holds: equal
    values are never split across bins, so there may be fewer bins than asked, never an
    empty one.

    Parameters
    ----------
    values : sequence of float
        The values (finite).
    bins : int
        Bins asked for, ``>= 1``.

    Returns
    -------
    list of list of int
        Positions into ``values``, bin by bin in increasing value, each bin in increasing
        value (then position).
    """
    if bins < 1:
        raise ValueError(f"quantile_bins needs bins >= 1; got {bins}")
    n = len(values)
    order = sorted(range(n), key=lambda i: (values[i], i))
    out: list[list[int]] = []
    start = 0
    for b in range(bins):
        end = n if b == bins - 1 else max((b + 1) * n // bins, start)
        while 0 < end < n and values[order[end]] == values[order[end - 1]]:
            end += 1
        if end > start:
            out.append(order[start:end])
            start = end
    return out
