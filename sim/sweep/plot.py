"""``sweep.png``: what the runs of a sweep measured (matplotlib's Agg canvas, no display)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from sim.io import atomic_path

__all__ = ["plot"]


def plot(path: Path, rows: Sequence[Mapping[str, Any]], name: str, r_a: float) -> None:
    """Histograms of minimum clearance and settle time, written atomically to ``path``.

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
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 4.0), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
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
        ax.set_title(f"{title}: {len(vals)} of {len(rows)} runs", fontsize=10)
    ax1.axvline(0.0, color="#d62728", lw=1.0, label="contact")
    ax1.axvline(r_a, color="#ff7f0e", lw=1.0, ls="--", label="r_a")
    ax1.legend(fontsize=8)
    fig.suptitle(f"sweep {name}: {len(rows)} runs")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
