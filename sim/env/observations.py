"""Each agent's observation: its own rows of the controller's :class:`Observation`.

An agent sees what the paper's agents may know (docs/controllers.md), nothing of the
others' rows: its own velocity and heading, the relative positions of the agents it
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
        free = {"velocity": (2,), "heading": (2,),
                **{key: (m[key], self._cols(key)) for key in _PADDED}}
        spaces: dict[str, Space[Any]] = {k: Box(-np.inf, np.inf, shape, np.float64)
                                  for k, shape in free.items()}
        for key in _PADDED:
            spaces[f"{key}_mask"] = Box(0.0, 1.0, (m[key],), np.float64)
        return Dict(spaces)

    def observe(self, obs: Observation, agents: list[int]) -> dict[int, dict[str, _F]]:
        """Each of ``agents``' observation, from its rows of ``obs`` alone."""
        m = self.sizes
        near, inside = obs.near, obs.near.sd < obs.radius
        o_inside = near.osd < obs.radius
        sensed_rows, channel_rows, link_rows = (self.sensed_rows, self.channel_rows,
                                                self.link_rows)
        inbox = (np.stack([_xy(obs.inbox[name]) for name in self.messages], axis=1)
                 .reshape(len(obs.channels), -1) if self.messages
                 else np.zeros((len(obs.channels), 0)))
        out = {}
        for i in agents:
            # the agent's side of each pair: d sd / d p_i and v_i - v_other
            mine = inside & ((near.i == i) | (near.j == i))
            sign = np.where(near.i[mine] == i, 1.0, -1.0)
            pairs = np.column_stack([near.sd[mine], _xy(sign * near.n[mine]),
                                     _xy(sign * obs.near_dv[mine])])
            rows = link_rows[i]
            lsign = np.where(self.task.links[rows, 0] == i, 1.0, -1.0)
            ob = o_inside & (near.oi == i)
            parts = {
                "sensed": _xy(obs.sensed[sensed_rows[i]]),
                "inbox": inbox[channel_rows[i]],
                "near": _nearest(pairs, self.k),
                "obstacles": _nearest(np.column_stack([near.osd[ob], _xy(near.on[ob])]),
                                      self.k),
                "links": np.column_stack([near.link_d[rows], _xy(lsign * near.link_n[rows])]),
            }
            one: dict[str, _F] = {
                "velocity": _xy(obs.v[i:i + 1])[0],
                "heading": np.array([np.cos(obs.phi[i]), np.sin(obs.phi[i])]),
            }
            for key, x in parts.items():
                one[key], one[f"{key}_mask"] = _padded(x, m[key], self._cols(key))
            out[i] = one
        return out

    def _cols(self, key: str) -> int:
        """Columns of the padded array ``key``: two per message in the inbox."""
        return 2 * len(self.messages) if key == "inbox" else _PADDED[key]


def _nearest(rows: _F, k: int) -> _F:
    """The ``k`` rows of least signed distance (column 0), nearest first (stable order)."""
    return rows[np.argsort(rows[:, 0], kind="stable")[:k]]


def _padded(x: _F, rows: int, cols: int) -> tuple[_F, _F]:
    """``x`` in ``rows`` rows (zeros below), and the mask of the rows it filled."""
    out, mask = np.zeros((rows, cols)), np.zeros(rows)
    m = len(x)
    out[:m] = x.reshape(m, cols)
    mask[:m] = 1.0
    return out, mask
