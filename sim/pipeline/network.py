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
        # per arrival step (mod slots): the send steps and channels of what arrives then
        self.pending: list[list[tuple[int, NDArray[np.int64]]]] = [
            [] for _ in range(self.slots)]
        self.ring: dict[str, NDArray[Any]] = {}  # per send step (mod slots), what was sent
        self.held: dict[str, NDArray[Any]] = {}
        self.held_at = np.zeros(c, np.int64)  # send step of what each channel holds
        self.lost = self.unsent = 0
        self.max_age = 0
        self._all = np.arange(c)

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
        c, k = len(self.senders), s.k
        sending = np.ones(c, bool)
        for agent, at in self.silent:
            if s.t >= at:
                sending &= self.senders != agent
        lost = np.zeros(c, bool) if not self.loss else self.rng.random(c) < self.loss
        lost &= sending
        n_lost = int(np.count_nonzero(lost))
        self.lost += n_lost
        self.unsent += c - int(np.count_nonzero(sending))
        s.events["messages_lost"] = n_lost
        for name, x in fresh.items():
            self.ring[name][k % self.slots] = x
        go = self._all[sending & ~lost]
        if self.span is None:
            self.pending[(k + self.fixed) % self.slots].append((k, go))
            return
        drawn = self.rng.uniform(self.span[0], self.span[1], c)[go]
        delay = (drawn / self.dt + 0.5).astype(np.int64)  # latency_steps, per message
        for d in range(latency_steps(self.span[0], self.dt), self.fixed + 1):
            group = go[delay == d]
            if len(group):
                self.pending[(k + d) % self.slots].append((k, group))

    def _deliver(self, k: int) -> None:
        arriving = self.pending[k % self.slots]
        for sent, rows in sorted(arriving, key=lambda x: x[0]):  # oldest first: newest wins
            rows = rows[self.held_at[rows] < sent]
            for name, held in self.held.items():
                held[rows] = self.ring[name][sent % self.slots, rows]
            self.held_at[rows] = sent
        arriving.clear()

    def summary(self) -> dict[str, Any]:
        return {"messages_lost": self.lost, "messages_not_sent": self.unsent,
                "max_message_age": self.max_age * self.dt,
                "latency_steps": ([latency_steps(self.span[0], self.dt), self.fixed]
                                  if self.span is not None else self.fixed)}
