"""Each agent's observation: its own rows of the controller's :class:`Observation`.

An agent sees what the paper's agents may know (docs/controllers.md), nothing of the
others' rows: its own velocity, heading and angular rate, the relative positions of the agents it
senses, the K nearest agent pairs and obstacles within the sensing radius (signed
distance, the gradient with respect to its own position, and for agents the relative
velocity), its maintained links, and what it heard on its channels. Every array has a fixed
shape, padded with zero rows beside a mask of ones and zeros, all float64.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from gymnasium.spaces import Box, Dict, Space
from numpy.typing import NDArray

from controllers.protocol import Observation, Task

__all__ = ["Layout"]

_F = NDArray[np.float64]
#: The padded arrays and their columns (the inbox: two per message, x and y).
_PADDED = {"sensed": 2, "inbox": 0, "near": 5, "obstacles": 3, "links": 3}


def _xy(z: NDArray[np.complex128]) -> _F:
    """``(m,)`` complex as ``(m, 2)`` float rows ``(x, y)``."""
    return np.stack([z.real, z.imag], axis=-1).astype(np.float64)


@dataclass(frozen=True, eq=False)
class Layout:
    """Where each agent's rows are, fixed for a run (the graphs and the links do not change).

    Parameters
    ----------
    task : Task
        The run's task (graphs, links).
    messages : tuple of str
        The message names the controller broadcasts, in inbox column order.
    k : int
        Rows for the nearest agent pairs and for the nearest obstacles.
    """

    task: Task
    messages: tuple[str, ...]
    k: int

    def __post_init__(self) -> None:
        if not (isinstance(self.k, int) and self.k >= 1):
            raise ValueError(f"max_neighbors = {self.k!r}; allowed: an integer >= 1")

    def _rows(self, owner: NDArray[np.int64]) -> list[NDArray[np.int64]]:
        return [np.flatnonzero(owner == i) for i in range(self.task.n)]

    @cached_property
    def sensed_rows(self) -> list[NDArray[np.int64]]:
        """Per agent, its rows of the sensing graph (the order of ``LocalAgent.sensed``)."""
        return self._rows(self.task.law.sensing[:, 0])

    @cached_property
    def channel_rows(self) -> list[NDArray[np.int64]]:
        """Per agent, the channels it hears on (``Task.channels`` rows ``(i, j)``)."""
        return self._rows(self.task.channels[:, 0])

    @cached_property
    def link_rows(self) -> list[NDArray[np.int64]]:
        """Per agent, the maintained links it is an end of."""
        links = self.task.links
        return [np.flatnonzero((links[:, 0] == i) | (links[:, 1] == i))
                for i in range(self.task.n)]

    @cached_property
    def sizes(self) -> dict[str, int]:
        """Rows of each padded array: the largest degree of each graph, and K."""
        def most(rows: list[NDArray[np.int64]]) -> int:
            return max((len(r) for r in rows), default=0)
        return {"sensed": most(self.sensed_rows), "inbox": most(self.channel_rows),
                "links": most(self.link_rows), "near": self.k, "obstacles": self.k}

    def space(self) -> Dict:
        """One agent's observation space (a new object; the environment caches one per
        agent)."""
        m = self.sizes
        free = {"velocity": (2,), "heading": (2,), "angular_rate": (1,),
                **{key: (m[key], self._cols(key)) for key in _PADDED}}
        spaces: dict[str, Space[Any]] = {k: Box(-np.inf, np.inf, shape, np.float64)
                                  for k, shape in free.items()}
        for key in _PADDED:
            spaces[f"{key}_mask"] = Box(0.0, 1.0, (m[key],), np.float64)
        return Dict(spaces)

    @cached_property
    def _tables(self) -> dict[str, tuple[NDArray[np.int64], _F]]:
        """Per fixed padded array, the source row of each agent's slot (0 where padded)
        and the mask of the slots that hold one."""
        return {"sensed": _table(self.sensed_rows, self.sizes["sensed"]),
                "inbox": _table(self.channel_rows, self.sizes["inbox"]),
                "links": _table(self.link_rows, self.sizes["links"])}

    def observe(self, obs: Observation, agents: list[int]) -> dict[int, dict[str, _F]]:
        """Each of ``agents``' observation, from its rows of ``obs`` alone (computed for
        the fleet at once, then split by agent)."""
        n, near, links = self.task.n, obs.near, self.task.links
        inbox = (np.concatenate([_xy(obs.inbox[name]) for name in self.messages], axis=1)
                 if self.messages else np.zeros((len(obs.channels), 0)))
        fleet = {"velocity": _xy(obs.v),
                 "heading": np.column_stack([np.cos(obs.phi), np.sin(obs.phi)]),
                 "angular_rate": np.asarray(obs.omega, np.float64)[:, None]}
        idx, mask = self._tables["links"]
        sign = np.where(links[idx, 0] == np.arange(n)[:, None], 1.0, -1.0) if len(links) \
            else np.ones(idx.shape)
        fixed = {"sensed": _xy(obs.sensed), "inbox": inbox,
                 "links": np.column_stack([near.link_d, _xy(near.link_n)])}
        for key, src in fixed.items():
            idx, mask = self._tables[key]
            rows = src[idx] if len(src) else np.zeros((*idx.shape, src.shape[1]))
            if key == "links":  # the gradient with respect to this end of the link
                rows[..., 1:] *= sign[..., None]
            fleet[key], fleet[f"{key}_mask"] = rows * mask[..., None], mask
        # each agent pair within the radius twice, once from each end: d sd / d p_own and
        # v_own - v_other
        inside = near.sd < obs.radius
        i, j = near.i[inside], near.j[inside]
        both = np.concatenate([near.n[inside], -near.n[inside]])
        dv = np.concatenate([obs.near_dv[inside], -obs.near_dv[inside]])
        pairs = np.column_stack([np.tile(near.sd[inside], 2), _xy(both), _xy(dv)])
        fleet["near"], fleet["near_mask"] = _nearest(np.concatenate([i, j]), pairs, n,
                                                     self.k)
        seen = near.osd < obs.radius
        fleet["obstacles"], fleet["obstacles_mask"] = _nearest(
            near.oi[seen], np.column_stack([near.osd[seen], _xy(near.on[seen])]), n, self.k)
        return {a: {key: x[a] for key, x in fleet.items()} for a in agents}

    def _cols(self, key: str) -> int:
        """Columns of the padded array ``key``: two per message in the inbox."""
        return 2 * len(self.messages) if key == "inbox" else _PADDED[key]


def _table(rows: list[NDArray[np.int64]], size: int) -> tuple[NDArray[np.int64], _F]:
    """Agent ``a``'s ``rows[a]`` in the first slots of a row of ``size`` (0 beyond), and
    the mask of the slots filled."""
    idx, mask = np.zeros((len(rows), size), np.int64), np.zeros((len(rows), size))
    for a, r in enumerate(rows):
        idx[a, :len(r)], mask[a, :len(r)] = r, 1.0
    return idx, mask


def _nearest(owner: NDArray[np.int64], rows: _F, n: int, k: int) -> tuple[_F, _F]:
    """Per agent, its ``k`` rows (``owner``) of least signed distance (column 0), nearest
    first, padded with zeros, and the mask of the slots filled."""
    order = np.lexsort((rows[:, 0], owner))
    who = owner[order]
    rank = np.arange(len(order)) - np.searchsorted(who, np.arange(n))[who]
    keep = rank < k
    out, mask = np.zeros((n, k, rows.shape[1])), np.zeros((n, k))
    out[who[keep], rank[keep]] = rows[order[keep]]
    mask[who[keep], rank[keep]] = 1.0
    return out, mask
