"""``compare.png``: pymunk's least clearance, the formation error and the largest |u| over
time, one colour per controller (matplotlib's Agg canvas, no display).

The lines are each controller's run 0 (the run of the video); with several runs a band
shades, at each time, the 10th to 90th percentile of the runs.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sim.core.io import atomic_path

__all__ = ["COLOURS", "plot"]

#: One colour per controller, in the order listed (matplotlib's tab10).
COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22", "#17becf")
#: The panels: series key, its time key, y label, log scale.
_PANELS = (("clearance", "tc", "least clearance (m), pymunk", False),
           ("error", "t", "formation error", True),
           ("umax", "t", "largest |u| (m/s^2)", False))


def _band(runs: Sequence[Mapping[str, np.ndarray]], key: str, tkey: str
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times and the 10th / 90th percentile over the runs of series ``key`` (shorter runs,
    which stopped early, padded with nan)."""
    longest = max(runs, key=lambda s: len(s[tkey]))
    t = np.asarray(longest[tkey])
    x = np.full((len(runs), len(t)), np.nan)
    for r, s in enumerate(runs):
        x[r, : len(s[key])] = s[key]
    with warnings.catch_warnings():  # all-nan columns (no pair measured) stay nan
        warnings.simplefilter("ignore", RuntimeWarning)
        lo, hi = np.nanpercentile(x, [10.0, 90.0], axis=0)
    return t, lo, hi


def plot(path: str | Path, name: str,
         series: Mapping[str, Sequence[Mapping[str, Any] | None]],
         r_a: float, audit_radius: float, seed: int) -> None:
    """Write ``compare.png`` atomically.

    Parameters
    ----------
    path : path
        The PNG.
    name : str
        The scenario's name (title).
    series : Mapping
        Per controller label, its runs' series in seed order (``tc``, ``clearance``, ``t``,
        ``error``, ``umax``; :func:`sim.compare.runs.work`), None for a run without a
        result (it is left out; without run 0, so is the controller's line).
    r_a, audit_radius : float
        Marked on the clearance panel beside contact (0); pymunk measures no pair beyond
        the audit radius.
    seed : int
        Seed of run 0 (title).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 8.0), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    runs = max((len(v) for v in series.values()), default=0)
    for (label, rows), colour in zip(series.items(), COLOURS * 10, strict=False):
        done = [s for s in rows if s is not None]
        for ax, (key, tkey, _, _) in zip(axes, _PANELS, strict=True):
            if runs > 1 and done:
                t, lo, hi = _band(done, key, tkey)
                ax.fill_between(t, lo, hi, color=colour, alpha=0.18, lw=0)
            if rows and rows[0] is not None:
                ax.plot(rows[0][tkey], rows[0][key], color=colour, lw=1.2, label=label)
    for ax, (_, _, ylabel, log) in zip(axes, _PANELS, strict=True):
        ax.set_ylabel(ylabel)
        if log:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0].axhline(0.0, color="black", lw=0.8, ls="-", label="contact")  # no line's colour
    axes[0].axhline(r_a, color="#7f7f7f", lw=0.8, ls="--", label=f"r_a = {r_a:g} m")
    axes[0].axhline(audit_radius, color="#7f7f7f", lw=0.8, ls=":",
                    label=f"audit radius {audit_radius:g} m (beyond: not measured)")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=7,
               fontsize=8, frameon=False)
    axes[-1].set_xlabel("t (s)")
    band = f"; bands: 10-90 % of {runs} runs" if runs > 1 else ""
    fig.suptitle(f"compare {name}: run 0 (seed {seed}){band}")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
