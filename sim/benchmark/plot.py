"""``benchmark.png``: score per family and controller, success against tier, and every
episode's score as a strip (matplotlib's Agg canvas, no display), from the leaderboard and
its rows only."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sim.benchmark.leaderboard import seeds_text
from sim.compare.plot import COLOURS
from sim.core.io import atomic_path

__all__ = ["PLOT_FILE", "plot"]

PLOT_FILE = "benchmark.png"


def plot(path: str | Path, data: Mapping[str, Any],
         rows: Sequence[Mapping[str, Any]]) -> None:
    """Write ``benchmark.png`` atomically: three panels, one colour per controller.

    Parameters
    ----------
    data : Mapping
        ``leaderboard.json``'s content.
    rows : sequence of Mapping
        Its ``episodes.jsonl`` rows.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    labels = list(data["controllers"])
    families = sorted({f for e in data["controllers"].values() for f in e["by_family"]})
    tiers = [t for t in ("ideal", "realistic", "harsh")
             if any(t in e["by_tier"] for e in data["controllers"].values())]
    tiers += sorted({t for e in data["controllers"].values() for t in e["by_tier"]}
                    - set(tiers))
    fig = Figure(figsize=(11.0, 9.0), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    bars, lines, strips = fig.subplots(3, 1)
    width = 0.8 / max(len(labels), 1)
    x = np.arange(len(families))
    for k, (label, colour) in enumerate(zip(labels, COLOURS * 10, strict=False)):
        e = data["controllers"][label]
        mean = [e["by_family"].get(f, {"score": {"mean": None}})["score"]["mean"]
                for f in families]
        ci = [e["by_family"].get(f, {"score": {"ci95": None}})["score"]["ci95"]
              for f in families]
        y = np.array([np.nan if m is None else m for m in mean])
        err = np.array([[0.0, 0.0] if c is None else [m - c[0], c[1] - m]
                        for m, c in zip(y, ci, strict=True)]).T
        bars.bar(x + (k - (len(labels) - 1) / 2) * width, y, width, yerr=err, color=colour,
                 label=label, capsize=2, error_kw={"lw": 0.8})
        rate = [e["by_tier"][t]["success"]["rate"] if t in e["by_tier"] else None
                for t in tiers]
        lines.plot(range(len(tiers)), [np.nan if r is None else r for r in rate], "o-",
                   color=colour, label=label)
        mine = sorted((r for r in rows if r["controller"] == label),
                      key=lambda r: str(r["episode_id"]))  # one order: one picture
        fx = [families.index(r["family"]) for r in mine]
        jitter = (np.arange(len(mine)) % 7 - 3) * width / 8
        strips.scatter(np.array(fx) + (k - (len(labels) - 1) / 2) * width + jitter,
                       [r["score"] for r in mine], s=9, color=colour, alpha=0.7)
    bars.set_xticks(x, families)
    bars.set_ylabel("score (mean over cells of seed means)")
    bars.set_ylim(0.0, 1.05)
    bars.legend(fontsize=8, ncol=len(labels), loc="upper right", frameon=False)
    lines.set_xticks(range(len(tiers)), tiers)
    lines.set_ylabel("success rate")
    lines.set_ylim(-0.05, 1.05)
    strips.set_xticks(x, families)
    strips.set_ylabel("episode score")
    strips.set_ylim(-0.05, 1.05)
    for ax in (bars, lines, strips):
        ax.grid(alpha=0.3)
    s = data["suite"]
    fig.suptitle(f"{s['name']} v{s['version']} ({seeds_text(data['selection'])}): score by "
                 "family with 95 % bootstrap intervals, success by tier, every episode")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", metadata={"Software": None})
