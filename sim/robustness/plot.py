"""``robustness.png``: per varied key, the collision-free rate (Wilson 95 % band), the
formation-reached rate, the median final error and the links lost against the level, one
line per controller; the predicted latency margins as vertical lines on a latency axis."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from sim.core.io import atomic_path

__all__ = ["plot"]

_PANELS = (("collision_free", "collision-free rate"),
           ("formation_reached", "formation-reached rate"),
           ("median_final_error", "median final error"),
           ("links_lost_mean", "links lost (mean)"))


def _series(entries: list[Mapping[str, Any]], key: str) -> tuple[list[float], list[Any]]:
    x = [e["level"] for e in entries]
    if key in ("collision_free", "formation_reached"):
        return x, [e[key]["rate"] for e in entries]
    return x, [e[key] for e in entries]


def plot(path: Path, data: Mapping[str, Any]) -> None:
    """Write ``robustness.png`` atomically to ``path`` from robustness.json's ``data``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = data["curves"]
    fig, axes = plt.subplots(len(curves), len(_PANELS), squeeze=False,
                             figsize=(4.2 * len(_PANELS), 3.3 * len(curves)))
    for row, curve in zip(axes, curves, strict=True):
        for ax, (key, label) in zip(row, _PANELS, strict=True):
            for name, entries in curve["controllers"].items():
                x, y = _series(entries, key)
                line, = ax.plot(x, [float("nan") if v is None else v for v in y], "o-",
                                label=name, markersize=3)
                if key == "collision_free":
                    lo = [e[key]["ci95"][0] if e[key]["ci95"] else float("nan")
                          for e in entries]
                    hi = [e[key]["ci95"][1] if e[key]["ci95"] else float("nan")
                          for e in entries]
                    ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2)
            margin = curve.get("predicted_margin")
            if margin:
                for which, style in (("continuous", "--"), ("sampled", ":")):
                    if margin.get(which) is not None:
                        ax.axvline(margin[which], color="k", ls=style, lw=0.8,
                                   label=f"predicted margin ({which})")
            if key == "median_final_error":
                ax.set_yscale("log")
            ax.set_xlabel(curve["key"])
            ax.set_title(label, fontsize=10)
        row[0].legend(fontsize=7)
    fig.suptitle(f"{Path(data['scenario']).name}: {data['runs']} runs per point")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90)
    plt.close(fig)
