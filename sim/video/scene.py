"""What the renderer is given: the :class:`Scene` of a run and one :class:`Frame` per video time.

Both validate and normalise their arrays on construction (array-likes and ``None`` for "none"
are accepted), so the drawing code can rely on shapes and dtypes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["CAMERAS", "Frame", "Scene"]

CAMERAS = ("auto", "fit", "follow")


def _rows(x: Any, dtype: type, tail: tuple[int, ...], name: str) -> np.ndarray:
    """``x`` as a (k, *tail) array (``None`` or empty: k = 0), else a ValueError naming it."""
    a: np.ndarray = np.asarray([] if x is None else x, dtype=dtype)
    if a.size == 0:
        a = a.reshape((0, *tail))
    if a.shape[1:] != tail:
        raise ValueError(f"{name}: expected shape (k, {', '.join(map(str, tail))}), "
                         f"got {a.shape}")
    return a


def _indices(x: Any, n: int, name: str) -> np.ndarray:
    """(k, 2) agent index pairs, each in 0..n-1."""
    e = _rows(x, np.int64, (2,), name)
    if e.size and (e.min() < 0 or e.max() >= n):
        raise ValueError(f"{name}: agent index out of range 0..{n - 1}")
    return e


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything about a run that is known before it starts (see docs/design.md).

    ``sensing`` rows (i, j) mean "i senses j" and are drawn as arrows j -> i; ``links`` are
    the maintained (communication) pairs, coloured by their distance against r_m, R_m.
    ``bounds`` (xmin, ymin, xmax, ymax) is the world box the run is expected to cover.
    ``camera``: "fit" shows ``bounds``; "follow" centres on the agents' centroid with the
    formation's bounding disc at ~60 % of the view's shorter side (zoom held while it is
    within 48-75 %); "auto" follows when, on the first frame, the formation's diameter is
    under 25 % of the bounds' geometric-mean side (bounds >= 4x the formation) or its boxes'
    bounding box covers under 1/16 of the bounds (a fleet that travels: its bounds are
    mostly its path), and fits otherwise (a fixed view is also cheaper to encode). Both
    keep every agent inside the view with a margin (:data:`sim.video.camera.MARGIN`).
    ``leaders`` (optional) get a dark outline. ``deviation_scale`` (m, optional): where a
    swarm is drawn without details (:attr:`sim.video.layers.View.detailed`), each box is
    coloured by its frame's ``deviation`` on a log scale up to it; 0 keeps the agents' own
    colours.
    ``projection`` (m per agent, optional): for robots driven through a point ahead of their
    centre (docs/robots.md), that point is marked with a dot; empty draws none.
    ``target`` (optional, (n,) complex): where the prediction puts each agent at the end of the run
    (:func:`sim.diagnose.prediction.final_formation`), drawn as faint
    outlines fading out over the first ``target_seconds`` (0: not drawn); empty: none.
    """

    name: str
    lengths: np.ndarray
    widths: np.ndarray
    colours: np.ndarray
    obstacles_c: np.ndarray
    obstacles_phi: np.ndarray
    obstacles_l: np.ndarray
    obstacles_w: np.ndarray
    sensing: np.ndarray
    links: np.ndarray
    r_a: float
    R_a: float
    r_m: float
    R_m: float
    bounds: tuple[float, float, float, float]
    camera: str = "auto"
    trail_seconds: float = 3.0
    leaders: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    deviation_scale: float = 0.0
    projection: np.ndarray = field(default_factory=lambda: np.zeros(0))
    target: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    target_seconds: float = 4.0

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "lengths", np.asarray(self.lengths, float).reshape(-1))
        s(self, "widths", np.asarray(self.widths, float).reshape(-1))
        n = self.lengths.size
        if self.widths.size != n:
            raise ValueError(f"Scene: {n} lengths but {self.widths.size} widths")
        s(self, "colours", _rows(self.colours, np.uint8, (3,), "Scene.colours"))
        if self.colours.shape[0] != n:
            raise ValueError(f"Scene.colours: {self.colours.shape[0]} colours for {n} agents")
        s(self, "obstacles_c", np.asarray(self.obstacles_c, complex).reshape(-1))
        m = self.obstacles_c.size
        for k in ("obstacles_phi", "obstacles_l", "obstacles_w"):
            v = np.asarray(getattr(self, k), float).reshape(-1)
            if v.size != m:
                raise ValueError(f"Scene.{k}: {v.size} values for {m} obstacles")
            s(self, k, v)
        for k in ("sensing", "links"):
            s(self, k, _indices(getattr(self, k), n, f"Scene.{k}"))
        s(self, "leaders", np.asarray(self.leaders, np.int64).reshape(-1))
        if self.leaders.size and (self.leaders.min() < 0 or self.leaders.max() >= n):
            raise ValueError(f"Scene.leaders: agent index out of range 0..{n - 1}")
        s(self, "target", np.asarray(self.target, complex).reshape(-1))
        if self.target.size not in (0, n) or not np.isfinite(self.target).all():
            raise ValueError(f"Scene.target: expected {n} finite positions or none, got "
                             f"{self.target.size} values")
        if not (math.isfinite(self.target_seconds) and self.target_seconds >= 0):
            raise ValueError(f"Scene.target_seconds must be finite and >= 0, "
                             f"got {self.target_seconds}")
        b = tuple(float(v) for v in self.bounds)
        if len(b) != 4 or not (b[2] > b[0] and b[3] > b[1]) or not all(map(math.isfinite, b)):
            raise ValueError(f"Scene.bounds must be (xmin, ymin, xmax, ymax), got {self.bounds}")
        s(self, "bounds", b)
        if not (math.isfinite(self.deviation_scale) and self.deviation_scale >= 0):
            raise ValueError(f"Scene.deviation_scale must be finite and >= 0, "
                             f"got {self.deviation_scale}")
        if self.camera not in CAMERAS:
            raise ValueError(f"Scene.camera must be 'auto', 'fit' or 'follow', "
                             f"got {self.camera!r}")

    @property
    def n(self) -> int:
        """Number of agents."""
        return int(self.lengths.size)


@dataclass(frozen=True, eq=False, init=False)
class Frame:
    """The state at one video time.

    ``p`` (n,) complex positions, ``phi`` (n,) headings; ``link_d`` the distance of each of
    the scene's links (empty: unknown, drawn neutral); ``avoid_active`` (n,) bool (default
    none); ``contacts`` complex points of the contacts that started since the last frame;
    ``hud`` extra "key: value" lines under the title and the time, in order; ``alert`` a
    line the HUD shows last, in the alert colour (e.g. a stall under way), or None;
    ``failed`` (n,) bool, agents whose fault has struck (drawn crossed out; default none);
    ``deviation`` (n,) each agent's distance to the fitted formation (m; empty: unknown).
    """

    t: float
    p: np.ndarray
    phi: np.ndarray
    link_d: np.ndarray
    avoid_active: np.ndarray
    contacts: np.ndarray
    hud: Mapping[str, str]
    alert: str | None
    failed: np.ndarray
    deviation: np.ndarray

    def __init__(self, t: float, p: ArrayLike, phi: ArrayLike, link_d: ArrayLike | None = None,
                 avoid_active: ArrayLike | None = None, contacts: ArrayLike | None = None,
                 hud: Mapping[str, str] | None = None, alert: str | None = None,
                 failed: ArrayLike | None = None, deviation: ArrayLike | None = None) -> None:
        s = object.__setattr__
        s(self, "t", t)
        s(self, "p", np.asarray(p, complex).reshape(-1))
        s(self, "phi", np.asarray(phi, float).reshape(-1))
        n = self.p.size
        s(self, "link_d", np.asarray([] if link_d is None else link_d, float).reshape(-1))
        aa = np.zeros(n, bool) if avoid_active is None else np.asarray(avoid_active)
        s(self, "avoid_active", aa.astype(bool).reshape(-1))
        s(self, "contacts", np.asarray([] if contacts is None else contacts,
                                       complex).reshape(-1))
        if self.phi.size != n or self.avoid_active.size != n:
            raise ValueError(f"Frame: p has {n} agents, phi {self.phi.size}, "
                             f"avoid_active {self.avoid_active.size}")
        s(self, "hud", {} if hud is None else hud)
        s(self, "alert", alert)
        bad = np.zeros(n, bool) if failed is None or np.size(failed) == 0 else failed
        s(self, "failed", np.asarray(bad, bool).reshape(-1))
        if self.failed.size != n:
            raise ValueError(f"Frame: p has {n} agents, failed {self.failed.size}")
        s(self, "deviation", np.asarray([] if deviation is None else deviation,
                                        float).reshape(-1))
        if self.deviation.size not in (0, n):
            raise ValueError(f"Frame: p has {n} agents, deviation {self.deviation.size}")
