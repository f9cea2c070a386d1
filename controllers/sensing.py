"""What an agent senses: signed distances to close agents, close obstacles and linked agents.

:class:`Proximity` is the geometry every controller and the run's metrics share: the agent
pairs that the broad phase cannot rule out within a cutoff, the agent-obstacle pairs
likewise, and every maintained link, each with its signed distance and gradient
(docs/paper.md §2). Pure numpy + scipy: no simulator imports.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from controllers.geometry import bounding_radius, box_table, signed_distance_indexed
from controllers.neighbours import NeighbourList, candidate_pairs_between, centre_line_gap

__all__ = ["Near", "Proximity", "Rectangles"]


@dataclass(frozen=True)
class Rectangles:
    """Static rectangles (obstacles): centres (complex), headings, lengths, widths."""

    c: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    phi: np.ndarray = field(default_factory=lambda: np.zeros(0))
    l: np.ndarray = field(default_factory=lambda: np.zeros(0))  # noqa: E741
    w: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __len__(self) -> int:
        return len(self.c)


@dataclass(slots=True)
class Near:
    """Signed distances and unit gradients ``d sd / d p_first`` of three pair sets.

    Attributes
    ----------
    i, j, sd, n : ndarray, (P,)
        Agent pairs ``i < j`` (sorted) that the broad phase cannot rule out within the
        cutoff: a superset of the pairs with ``sd < cutoff``.
    oi, ok, osd, on : ndarray, (Q,)
        Agent ``oi`` against obstacle ``ok``, likewise (sorted).
    link_d, link_n : ndarray, (K,)
        Every maintained link, in the order of the links array.

    A slotted record, not a frozen one: one is made every control step, and a frozen
    dataclass sets each field through ``object.__setattr__`` (about 0.15 us a field).
    """

    i: np.ndarray
    j: np.ndarray
    sd: np.ndarray
    n: np.ndarray
    oi: np.ndarray
    ok: np.ndarray
    osd: np.ndarray
    on: np.ndarray
    link_d: np.ndarray
    link_n: np.ndarray


class Proximity:
    """:class:`Near` for the agents' poses, one call per control step.

    Parameters
    ----------
    lengths, widths : (n,) arrays
        Agent box sizes.
    obstacles : Rectangles
        Static obstacles.
    links : (K, 2) int array
        Maintained pairs ``i < j``.
    cutoff : float
        Pairs closer than this are reported.
    """

    #: The Verlet list's class (the compiled proximity puts its compiled list here).
    neighbour_list: type[NeighbourList] = NeighbourList

    def __init__(self, lengths: np.ndarray, widths: np.ndarray, obstacles: Rectangles,
                 links: np.ndarray, cutoff: float) -> None:
        self.lengths = np.asarray(lengths, float)
        self.widths = np.asarray(widths, float)
        self.radius = bounding_radius(self.lengths, self.widths)
        self.obstacles = obstacles
        self.obs_radius = bounding_radius(obstacles.l, obstacles.w)
        obs_rows = box_table(obstacles.c, np.exp(1j * obstacles.phi), obstacles.l, obstacles.w)
        self._boxes = np.concatenate([np.zeros((len(self.lengths), 6)), obs_rows])
        self.links = np.asarray(links, np.int64).reshape(-1, 2)
        self.cutoff = float(cutoff)
        # Verlet skin: agents move ~0.01-0.02 m per step, so a list lasts many steps.
        self.neighbours = self.neighbour_list(self.radius, self.cutoff, skin=0.5 * self.cutoff)
        self._link_key = self.links[:, 0] * len(self.lengths) + self.links[:, 1]

    def __call__(self, p: np.ndarray, phi: np.ndarray) -> Near:
        """The three pair sets at positions ``p`` (complex) and headings ``phi``.

        One ``signed_distance_indexed`` call for all three sets (per-call numpy overhead,
        not arithmetic, dominates at small N); a link that is also a close pair is computed
        once.
        """
        L, W, obs, n = self.lengths, self.widths, self.obstacles, len(self.lengths)
        e = np.exp(1j * phi)  # one rotation per box, shared by all its pairs
        i, j = self.neighbours(p)
        near = centre_line_gap(p[i], e[i], L[i], W[i], p[j], e[j], L[j], W[j]) <= self.cutoff
        i, j = i[near], j[near]
        oi, ok = candidate_pairs_between(p, self.radius, obs.c, self.obs_radius, self.cutoff)
        # Pairs are sorted, so their keys are too: find the links among them.
        key = i * n + j
        at = np.minimum(np.searchsorted(key, self._link_key), max(len(key) - 1, 0))
        shared = key[at] == self._link_key if len(key) else np.zeros(len(self.links), bool)
        own = np.flatnonzero(~shared)  # links that are not close pairs: computed after them
        cut = len(i) + len(oi)
        at[own] = cut + np.arange(len(own))  # where each link's distance lands
        # Agents in rows 0..n-1 of the table, obstacles after them.
        self._boxes[:n] = box_table(p, e, L, W)
        li, lj = self.links[own, 0], self.links[own, 1]
        sd, nvec = signed_distance_indexed(self._boxes, np.concatenate([i, oi, li]),
                                           np.concatenate([j, n + ok, lj]))
        k = len(i)
        return Near(i, j, sd[:k], nvec[:k], oi, ok, sd[k:cut], nvec[k:cut], sd[at], nvec[at])
