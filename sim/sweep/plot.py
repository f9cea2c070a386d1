"""``sweep.png``: what the runs of a sweep measured, and how each outcome rate moves with
each drawn parameter (matplotlib's Agg canvas, no display; same rows, same bytes).

The axes sit at fixed margins in inches rather than under a layout engine: constrained
layout measured every artist in two extra passes over the figure before the drawing one,
which took more than half of the figure's time.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from sim.core.io import atomic_path

__all__ = ["plot", "preload"]

#: Parameter panels per row of the figure.
_COLUMNS = 3
#: Heights (inches) of the band of histograms, suptitle included, and of a row of panels.
_TOP_BAND, _PANEL_BAND = 4.0, 3.2
#: Margins (inches): above the histograms (the suptitle), above each axes (its title),
#: below it (tick labels and x label), left of the first column and between columns (tick
#: labels and y label), right of the last.
_SUPTITLE, _TITLE, _BELOW, _LEFT, _GAP, _RIGHT = 0.45, 0.3, 0.55, 0.8, 0.85, 0.2
#: Axes titles at the top edge, where matplotlib would put them too: its automatic height
#: measures the axes' tick labels at every draw to dodge ticks at the top, which have none.
_TITLE_Y = 1.0
#: Outcomes drawn in each parameter panel: key of the bin's rates, label, colour, marker.
_OUTCOMES = (("collision_free", "collision-free", "#1f77b4", "o"),
             ("passed", "passed", "#2ca02c", "s"),
             ("connectivity_kept", "links kept", "#ff7f0e", "^"),
             ("formation_reached", "formation reached", "#9467bd", "D"))


def plot(path: Path, rows: Sequence[Mapping[str, Any]], name: str, r_a: float,
         by_parameter: Mapping[str, Mapping[str, Any]]) -> None:
    """Write ``sweep.png`` atomically to ``path``.

    The top row holds the histograms of minimum clearance and settle time; below, one panel
    per drawn parameter shows every outcome rate per bin of the parameter (bins shaded in
    turn), near the bin's middle, with its Wilson 95% interval as a vertical bar.

    Parameters
    ----------
    path : pathlib.Path
        The PNG to write.
    rows : sequence of Mapping
        The sweep's rows.
    name : str
        The scenario's name (title).
    r_a : float
        The avoidance radius, marked on the clearance histogram beside contact (0).
    by_parameter : Mapping
        ``sweep.json``'s ``by_parameter`` (:func:`sim.sweep.explain.by_parameter`).
    """
    canvas, figure = _matplotlib()
    panel_rows = math.ceil(len(by_parameter) / _COLUMNS)
    fig = figure(figsize=(10.0, _TOP_BAND + _PANEL_BAND * panel_rows), dpi=100)
    canvas(fig)
    top = _SUPTITLE, _TOP_BAND - _SUPTITLE
    _histograms([_axes(fig, top, 2, k) for k in range(2)], rows, r_a)
    for k, (param, binned) in enumerate(by_parameter.items()):
        band = _TOP_BAND + _PANEL_BAND * (k // _COLUMNS), _PANEL_BAND
        ax = _axes(fig, band, _COLUMNS, k % _COLUMNS)
        _rates_panel(ax, param, binned)
        if k == 0:
            ax.legend(fontsize=7, loc="lower left")
    fig.suptitle(f"sweep {name}: {len(rows)} runs")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")


def preload() -> threading.Thread:
    """Start importing matplotlib in a thread, and return it (join it before :func:`plot`).

    The sweep calls it before its runs: the import (over a second) then overlaps the pool's
    start and the runs, during which the sweep process only waits, instead of following the
    last run. It is imported on demand otherwise, to keep it out of the worker processes.
    """
    thread = threading.Thread(target=_matplotlib, daemon=True, name="rectform-matplotlib")
    thread.start()
    return thread


def _matplotlib() -> tuple[Any, Any]:
    """matplotlib's Agg canvas and Figure classes (importing them)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    return FigureCanvasAgg, Figure


def _axes(fig: Any, band: tuple[float, float], columns: int, column: int) -> Any:
    """Axes ``column`` of ``columns`` side by side in ``band`` (its top, inches below the
    figure's top, and its height), leaving the margins for titles and labels."""
    width, height = fig.get_size_inches()
    top, band_height = band
    w = (width - _LEFT - _RIGHT - _GAP * (columns - 1)) / columns
    h = band_height - _TITLE - _BELOW
    left, bottom = _LEFT + column * (w + _GAP), height - top - band_height + _BELOW
    return fig.add_axes((left / width, bottom / height, w / width, h / height))


def _histograms(axes: Sequence[Any], rows: Sequence[Mapping[str, Any]], r_a: float) -> None:
    """Histograms of pymunk's minimum clearance (contact and r_a marked) and settle time."""
    ax1, ax2 = axes
    clr = [r["min_clearance"] for r in rows if r["min_clearance"] is not None]
    settle = [r["settle_time"] for r in rows if r["settle_time"] is not None]
    for ax, vals, label, title in (
        (ax1, clr, "minimum clearance (m, pymunk)", "minimum clearance"),
        (ax2, settle, "settle time (s)", "settle time (runs that settled)"),
    ):
        if vals:
            ax.hist(vals, bins=min(30, max(5, len(vals) // 3)), color="#1f77b4")
        else:
            ax.text(0.5, 0.5, "no value", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.set_title(f"{title}: {len(vals)} of {len(rows)} runs", fontsize=10, y=_TITLE_Y)
    ax1.axvline(0.0, color="#d62728", lw=1.0, label="contact")
    ax1.axvline(r_a, color="#ff7f0e", lw=1.0, ls="--", label="r_a")
    ax1.legend(fontsize=8)


def _rates_panel(ax: Any, param: str, binned: Mapping[str, Any]) -> None:
    """Every outcome's rate per bin of ``param`` with its Wilson interval; the bins are
    shaded in turn, and the outcomes shifted apart within each bin so their bars do not
    hide each other."""
    bins = binned["bins"]
    for k, b in enumerate(bins):
        if k % 2 == 0:
            ax.axvspan(b["low"], b["high"], color="#000000", alpha=0.06, lw=0)
    for j, (key, label, colour, marker) in enumerate(_OUTCOMES):
        step = (j - (len(_OUTCOMES) - 1) / 2) * 0.15
        xs = [(b["low"] + b["high"]) / 2 + step * (b["high"] - b["low"]) for b in bins]
        rates = [b["rates"][key] for b in bins]
        ys = [r["rate"] for r in rates]
        # max(0, ...): a Wilson bound of a 0 or 100 % rate can miss it by rounding
        yerr = [[max(0.0, y - r["ci95"][0]) for y, r in zip(ys, rates, strict=True)],
                [max(0.0, r["ci95"][1] - y) for y, r in zip(ys, rates, strict=True)]]
        ax.errorbar(xs, ys, yerr=yerr, color=colour, marker=marker, ms=4, lw=1.0, capsize=2,
                    label=label)
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel(param)
    ax.set_ylabel("rate (95% Wilson)")
    missing = binned["missing"]
    note = f", {missing} without" if missing else ""
    ax.set_title(f"{param}: {sum(b['runs'] for b in bins)} runs in {len(bins)} bins{note}",
                 fontsize=9, y=_TITLE_Y)
