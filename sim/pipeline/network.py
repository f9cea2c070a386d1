"""The channels between agents (``disturbances.comms`` and ``silent`` faults): messages
take whole control steps to arrive, may be lost, and a receiver keeps the newest by send
time.

Before its first message from a sender arrives, a receiver holds that sender's message of
step 0 (its initial p~0 and v~0, which the task gives every agent), so a delayed run starts
from the same state as an undelayed one. The age of what each channel holds is recorded.

The schedule (which message each channel holds, sent when) is one compiled call per step,
:func:`_schedule`; the random draws stay the stage's own numpy calls, in the same order.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from controllers.kernels.cache import cached_njit
from sim.pipeline.step import Step
from sim.scenario.disturbances import latency_steps

__all__ = ["MessageNetwork"]

_NO_DRAWS = np.zeros(0)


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
        self.ring: dict[str, NDArray[Any]] = {}  # per send step (mod slots), what was sent
        self.held: dict[str, NDArray[Any]] = {}
        self.held_at = np.zeros(c, np.int64)  # send step of what each channel holds
        # per channel and arrival step (mod slots): the newest send step arriving then
        self.arriving = np.full((c, self.slots), -1, np.int64)
        self.lost = self.unsent = 0
        self.max_age = 0
        self._struck: tuple[bool, ...] | None = None  # the silent faults _sending last saw
        self._sending_mask = np.ones(c, bool)

    def __call__(self, s: Step) -> None:
        fresh, k = s.inbox, s.k
        if k == 0:  # the initial messages are known to every agent
            self.held = {name: x.copy() for name, x in fresh.items()}
            self.ring = {name: np.zeros((self.slots, len(x)), x.dtype)
                         for name, x in fresh.items()}
            s.events["messages_lost"] = 0
            age = 0
        else:
            for name, x in fresh.items():
                self.ring[name][k % self.slots] = x
            sending = self._sending(s.t)
            # the draws: this stage's stream, in this order (losses, then latencies)
            u = self.rng.random(len(sending)) if self.loss else _NO_DRAWS
            drawn = (self.rng.uniform(self.span[0], self.span[1], len(sending))
                     if self.span is not None else _NO_DRAWS)
            rows, at, age, n_lost, n_unsent = _schedule(
                k, sending, u, self.loss, drawn, self.dt, self.fixed, self.arriving,
                self.held_at)
            self.lost += n_lost
            self.unsent += n_unsent
            s.events["messages_lost"] = n_lost
            for name, held in self.held.items():  # newest by send time wins
                held[rows] = self.ring[name].ravel()[at]  # flat: half a 2-D gather's time
        self.max_age = max(self.max_age, age)
        s.events["message_age"] = age * self.dt
        s.inbox = {name: x.copy() for name, x in self.held.items()}

    def _sending(self, t: float) -> NDArray[np.bool_]:
        """Which channels' senders still send at ``t`` (silent faults; the same array
        until another fault strikes)."""
        struck = tuple(t >= at for _, at in self.silent)
        if struck != self._struck:
            self._struck = struck
            self._sending_mask = np.ones(len(self.senders), bool)
            for (agent, _), now in zip(self.silent, struck, strict=True):
                if now:
                    self._sending_mask &= self.senders != agent
        return self._sending_mask

    def summary(self) -> dict[str, Any]:
        return {"messages_lost": self.lost, "messages_not_sent": self.unsent,
                "max_message_age": self.max_age * self.dt,
                "latency_steps": ([latency_steps(self.span[0], self.dt), self.fixed]
                                  if self.span is not None else self.fixed)}


@cached_njit
def _schedule(k: int, sending: np.ndarray, u: np.ndarray, loss: float, drawn: np.ndarray,
              dt: float, fixed: int, arriving: np.ndarray, held_at: np.ndarray) -> tuple:
    """Send step ``k``'s messages and deliver what arrives at ``k``.

    A channel's message is sent if ``sending``, lost if ``u < loss`` (``u`` empty: none
    lost), and takes ``latency_steps(drawn)`` steps (``drawn`` empty: ``fixed``). Updates
    ``arriving`` (per channel and arrival step mod slots, the newest send step arriving
    then: later sends overwrite earlier ones, so the newest wins) and ``held_at`` (the
    send step of what each channel holds; a message replaces it only if sent later).
    Returns the channels whose held message is replaced, where each takes it from in the
    ring of sent messages flattened (``slot * C + channel``), the age in steps of the oldest
    message held, and the messages lost and not sent.
    """
    c, slots = arriving.shape
    here = k % slots
    rows = np.empty(c, np.int64)
    at = np.empty(c, np.int64)
    m = age = lost = unsent = 0
    for ch in range(c):
        if not sending[ch]:
            unsent += 1
        elif len(u) and u[ch] < loss:
            lost += 1
        else:
            delay = int(drawn[ch] / dt + 0.5) if len(drawn) else fixed  # latency_steps
            due = here + delay  # (k + delay) % slots: delay < slots
            arriving[ch, due - slots if due >= slots else due] = k
        sent = arriving[ch, here]
        arriving[ch, here] = -1
        if sent >= 0 and held_at[ch] < sent:
            rows[m], at[m] = ch, (sent % slots) * c + ch
            m += 1
            held_at[ch] = sent
        age = max(age, k - held_at[ch])
    return rows[:m], at[:m], age, lost, unsent
