"""The channels between agents (``disturbances.comms`` and ``silent`` faults): messages
take whole control steps to arrive, may be lost, and a receiver keeps the newest by send
time.

Before its first message from a sender arrives, a receiver holds that sender's message of
step 0 (its initial p~0 and v~0, which the task gives every agent), so a delayed run starts
from the same state as an undelayed one. The age of what each channel holds is recorded.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from sim.pipeline.step import Step
from sim.scenario.disturbances import latency_steps

__all__ = ["MessageNetwork"]


class MessageNetwork:
    """Delivers each channel's messages after their latency, unless lost or never sent.

    Parameters
    ----------
    senders : ndarray of int64, (C,)
        The sender of each channel (``Task.channels[:, 1]``).
    dt : float
        Control period (s).
    latency : float or (float, float)
        Fixed latency, or the range each message's latency is drawn from (uniform, s);
        rounded to whole steps by :func:`~sim.scenario.disturbances.latency_steps`.
    loss : float
        Probability that a message is lost.
    silent : list of (int, float)
        Agents that stop sending, and from when (s).
    rng : numpy.random.Generator
        This stage's stream (latency draws, then losses).
    """

    def __init__(self, senders: NDArray[np.int64], dt: float, latency: float | tuple[float, float],
                 loss: float, silent: list[tuple[int, float]], rng: np.random.Generator) -> None:
        self.senders, self.dt, self.loss, self.rng = senders, dt, loss, rng
        self.span = latency if isinstance(latency, tuple) else None
        hi = latency[1] if isinstance(latency, tuple) else latency
        self.fixed = latency_steps(hi, dt)
        self.slots = self.fixed + 1  # a message sent at k has arrived by k + slots - 1
        c = len(senders)
        self.silent = silent
        self.arrival = np.full((self.slots, c), -1, np.int64)  # -1: nothing pending
        self.sent_at = np.full(self.slots, -1, np.int64)
        self.ring: dict[str, NDArray[Any]] = {}
        self.held: dict[str, NDArray[Any]] = {}
        self.held_at = np.zeros(c, np.int64)  # send step of what each channel holds
        self.lost = self.unsent = 0
        self.max_age = 0
        self._rows = np.arange(c)

    def __call__(self, s: Step) -> None:
        fresh, k = s.inbox, s.k
        if k == 0:  # the initial messages are known to every agent
            self.held = {name: x.copy() for name, x in fresh.items()}
            self.ring = {name: np.zeros((self.slots, len(x)), x.dtype)
                         for name, x in fresh.items()}
            s.events["messages_lost"] = 0
        else:
            self._send(s, fresh)
            self._deliver(k)
        age = int((k - self.held_at).max(initial=0))
        self.max_age = max(self.max_age, age)
        s.events["message_age"] = age * self.dt
        s.inbox = {name: x.copy() for name, x in self.held.items()}

    def _send(self, s: Step, fresh: dict[str, NDArray[Any]]) -> None:
        c, k, slot = len(self.senders), s.k, s.k % self.slots
        sending = np.ones(c, bool)
        for agent, at in self.silent:
            if s.t >= at:
                sending &= self.senders != agent
        if self.span is None:
            delay: NDArray[np.int64] | int = self.fixed
        else:
            drawn = self.rng.uniform(self.span[0], self.span[1], c)
            delay = (drawn / self.dt + 0.5).astype(np.int64)  # latency_steps, per message
        lost = np.zeros(c, bool) if not self.loss else self.rng.random(c) < self.loss
        lost &= sending
        self.lost += int(np.count_nonzero(lost))
        self.unsent += c - int(np.count_nonzero(sending))
        s.events["messages_lost"] = int(np.count_nonzero(lost))
        for name, x in fresh.items():
            self.ring[name][slot] = x
        self.sent_at[slot] = k
        self.arrival[slot] = np.where(sending & ~lost, k + delay, -1)

    def _deliver(self, k: int) -> None:
        ready = (self.arrival >= 0) & (self.arrival <= k)
        sent = np.where(ready, self.sent_at[:, None], -1)
        best = sent.argmax(axis=0)
        newest = sent[best, self._rows]
        newer = newest > self.held_at
        if newer.any():
            rows, from_slot = self._rows[newer], best[newer]
            for name, held in self.held.items():
                held[rows] = self.ring[name][from_slot, rows]
            self.held_at[rows] = newest[newer]
        self.arrival[ready] = -1

    def summary(self) -> dict[str, Any]:
        return {"messages_lost": self.lost, "messages_not_sent": self.unsent,
                "max_message_age": self.max_age * self.dt,
                "latency_steps": ([latency_steps(self.span[0], self.dt), self.fixed]
                                  if self.span is not None else self.fixed)}
