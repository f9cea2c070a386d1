"""Stalls, detected while a run goes on: agents held at a barrier while the formation error
does not converge toward its tolerance (docs/paper.md §4, §5).

Progress is judged by the pace of the error's lows: its lowest value over the last
``window`` seconds, ``m(t)``, against its lowest over the window before, ``m(t - window)``
(lows, so an error that oscillates on its way down is judged by its troughs, and one that
rises while the avoidance reshapes the formation by where it falls to). The low fell by
the factor ``q = m(t) / m(t - window)`` in a window; at that pace it would take
``windows(t) = ln(m(t) / tolerance) / ln(1 / q)`` more windows to reach ``tolerance``
(``inf`` when it did not fall). A stall holds at step ``t`` when

* both windows are full: the run has gone on for two windows since it started, since a
  leader's reference last moved and since the error's stretch at or above ``tolerance``
  began (a settled formation is not a stall, and a stall never covers a time the
  formation was within tolerance),
* the error is not converging: ``windows(t) > horizon`` (:data:`HORIZON`, tuned in
  docs/diagnostics.md), and the low fell slower than the linear loop's slowest mode
  (``ln(1 / q) / window < decay_rate``, docs/paper.md §3): a formation that converges as
  fast as the linear loop predicts is never a stall, however long it takes,
* the error is at or above ``tolerance`` and no leader's reference moves (``driven``): a
  formation that tracks moving leaders lags them, and its error follows their turns
  rather than a barrier, and
* some pair was held at a barrier at some step of the last window: two agents, or an agent
  and an obstacle, within ``R_a`` of each other (the avoidance term of eq. 5 is active), or
  a maintained link beyond ``r_m`` (the maintenance term of eq. 7 pulls it back from
  ``R_m``). Agents held at ``R_a`` chatter across it, so a single step without a held pair
  proves nothing.

A stall starts at the start of the two windows in which it was first seen (the last step
at or before ``t - 2 window``), or later, at the start of the error's stretch above
``tolerance``. It ends when the error converges again or settles (at that step), when a
leader's reference moves (at that step: the windows start again from there), or when no
pair has been held for a whole window (at the first step without a held pair), or at the
last step fed. One that starts again before the previous one ended continues it.

:attr:`StallDetector.most_windows` and :attr:`StallDetector.last_windows` keep the largest
``windows(t)`` of the steps where all but the horizon held: a stall occurs at a horizon
below the first, and is open at the end below the second (docs/diagnostics.md tunes the
horizon from them).

The run loop feeds one :meth:`StallDetector.update` per sample of the trajectory (the
window is seconds long; the sampling rate resolves it)::

    detector, fit = stall_detector(setup, prediction.decay_rate), FormationFit(setup.law.beta)
    ...
    held = held_pairs(obs.near, setup.links, gains.R_a, gains.r_m)
    detector.update(t, float(fit(p)[2]), np.abs(v), held, driven=leaders_moving)
    ...
    summary["stalls"] = detector.stalls()

Each update costs O(1) amortised (four deques) plus O(held pairs) while a stall is open.
"""

from __future__ import annotations

import math
from collections import deque
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controllers.sensing import Near
from sim.core.summary import Stall

if TYPE_CHECKING:  # pragma: no cover
    from sim.scenario import Setup

__all__ = ["DEFAULT_WINDOW", "HORIZON", "KINDS", "MAX_PAIRS", "Held", "StallDetector",
           "held_pairs", "stall_detector"]

#: Seconds of each of the two windows whose error lows give the pace (when
#: ``expect.stall_window`` is not given).
DEFAULT_WINDOW = 5.0
#: A stall's error would need more than this many windows, at the pace of its lows, to
#: reach the tolerance (tuned on the tuning seeds of docs/diagnostics.md).
HORIZON = 1.11
#: Kinds of held pairs, in the order they are reported.
KINDS = ("agent-agent", "agent-obstacle", "link")
#: Pairs of each kind listed per stall (the count is always complete).
MAX_PAIRS = 100

_EMPTY = np.zeros((0, 2), np.int64)


class Held:
    """Pairs held at a barrier at one step, each an ``int64 (P, 2)`` array.

    :func:`held_pairs` builds the arrays only when they are read: the detector is fed at
    every sample but reads the pairs only while a stall is open.

    Attributes
    ----------
    agents : ndarray
        Agent pairs ``(i, j)`` within ``R_a`` of each other.
    obstacles : ndarray
        ``(agent, obstacle)`` pairs within ``R_a``.
    links : ndarray
        Maintained links ``(i, j)`` beyond ``r_m``.
    """

    __slots__ = ("_any", "_pairs", "_source")

    def __init__(self, agents: ArrayLike = _EMPTY, obstacles: ArrayLike = _EMPTY,
                 links: ArrayLike = _EMPTY) -> None:
        pairs = tuple(np.asarray(x, np.int64).reshape(-1, 2) for x in (agents, obstacles, links))
        self._pairs: tuple[NDArray[np.int64], ...] | None = pairs
        self._source: tuple[Near, NDArray[np.int64], float, float] | None = None
        self._any = any(len(x) for x in pairs)

    @classmethod
    def _of(cls, near: Near, links: NDArray[np.int64], R_a: float, r_m: float) -> Held:
        held = cls.__new__(cls)
        held._pairs, held._source = None, (near, links, R_a, r_m)
        # the nearest pair and the longest link decide; fmin/fmax skip a NaN as < and > do
        held._any = bool(np.fmin.reduce(near.sd, initial=np.inf) < R_a
                         or np.fmin.reduce(near.osd, initial=np.inf) < R_a
                         or np.fmax.reduce(near.link_d, initial=-np.inf) > r_m)
        return held

    def __bool__(self) -> bool:
        return self._any

    def by_kind(self) -> tuple[NDArray[np.int64], ...]:
        """The three arrays in the order of :data:`KINDS`."""
        if self._pairs is None:
            assert self._source is not None
            near, links, R_a, r_m = self._source
            a, o, k = near.sd < R_a, near.osd < R_a, near.link_d > r_m
            self._pairs = (np.column_stack([near.i[a], near.j[a]]).astype(np.int64),
                           np.column_stack([near.oi[o], near.ok[o]]).astype(np.int64),
                           links[k])
            self._source = None
        return self._pairs

    @property
    def agents(self) -> NDArray[np.int64]:
        return self.by_kind()[0]

    @property
    def obstacles(self) -> NDArray[np.int64]:
        return self.by_kind()[1]

    @property
    def links(self) -> NDArray[np.int64]:
        return self.by_kind()[2]


def held_pairs(near: Near, links: ArrayLike, R_a: float, r_m: float) -> Held:
    """The pairs held at a barrier, from a control step's distances
    (:class:`~controllers.sensing.Near`).

    Same tests as the law: ``d < R_a`` activates avoidance, ``d > r_m`` maintenance
    (docs/paper.md §4).

    Parameters
    ----------
    near : Near
        The step's signed distances (agent pairs, agent-obstacle pairs, links). Its arrays
        are read again when the pairs are, so they must not be overwritten meanwhile.
    links : array_like of int, (K, 2)
        The maintained links, in the order of ``near.link_d``.
    R_a, r_m : float
        Avoidance radius and start of the maintenance band.
    """
    return Held._of(near, np.asarray(links, np.int64).reshape(-1, 2), R_a, r_m)


class _Stall:
    """One stall while it is recorded."""

    def __init__(self, start: float, error: float, mean_speed: float, max_speed: float) -> None:
        self.start, self.end = start, start
        self.error, self.mean_speed, self.max_speed = error, mean_speed, max_speed
        self.open = True
        self.pairs: tuple[set[tuple[int, int]], ...] = (set(), set(), set())

    def add(self, held: Held) -> None:
        for seen, arr in zip(self.pairs, held.by_kind(), strict=True):
            if len(arr):
                seen.update(map(tuple, arr.tolist()))

    def as_dict(self) -> Stall:
        kinds = [k for k, seen in zip(KINDS, self.pairs, strict=True) if seen]
        return {
            "start": self.start, "end": self.end, "ongoing": self.open,
            "kind": "+".join(kinds),
            "pairs": {k: [list(p) for p in sorted(seen)[:MAX_PAIRS]]
                      for k, seen in zip(KINDS, self.pairs, strict=True) if seen},
            "pair_counts": {k: len(seen) for k, seen in zip(KINDS, self.pairs, strict=True)
                            if seen},
            "error": self.error,
            "speed": {"mean": self.mean_speed, "max": self.max_speed},
        }


class StallDetector:
    """Online stall detection, fed once per sample (see the module docstring).

    Parameters
    ----------
    window : float
        Seconds of each of the two windows whose lows give the error's pace (> 0).
    tolerance : float
        An error below this is settled, never a stall (> 0; ``expect.settle_tolerance``).
    horizon : float
        Windows within which the error, at its pace, must reach ``tolerance`` (> 0).
    decay_rate : float
        The linear loop's slowest decay rate (1/s, >= 0, ``Prediction.decay_rate``): an error
        that falls at least this fast is converging. ``inf`` leaves the horizon alone.
    """

    def __init__(self, window: float = DEFAULT_WINDOW, *, tolerance: float = 0.05,
                 horizon: float = HORIZON, decay_rate: float = math.inf) -> None:
        for name, value in (("window", window), ("tolerance", tolerance),
                            ("horizon", horizon)):
            if not value > 0:
                raise ValueError(f"stall {name} must be > 0, got {value!r}")
        if not decay_rate >= 0:
            raise ValueError(f"stall decay_rate must be >= 0 /s, got {decay_rate!r}")
        self.window = float(window)
        self.tolerance = float(tolerance)
        self.horizon = float(horizon)
        self.decay_rate = float(decay_rate)
        # (t, error, mean speed, max speed) of the steps in the two windows, oldest first;
        # once they are full the oldest is their start, the last step at or before
        # t - 2 window.
        self._steps: deque[tuple[float, float, float, float]] = deque()
        # the steps of the last window, and the sliding minima of the error over the window
        # before and the last: (t, error), increasing errors, oldest first
        self._last: deque[tuple[float, float]] = deque()
        self._lows: tuple[deque[tuple[float, float]], deque[tuple[float, float]]] = (
            deque(), deque())
        self._t = -math.inf
        self._held_t = -math.inf  # last step with a held pair
        self._last_held = Held()  # its pairs
        self._released = math.inf  # first step without one after it
        self._above = math.inf  # first step of the error's stretch at or above the tolerance
        self._stalls: list[_Stall] = []
        self._slack = 1e-9 * max(1.0, self.window)  # time rounding in t - window
        self.most_windows = 0.0
        self.last_windows = 0.0

    @property
    def stalled(self) -> bool:
        """A stall is open at the last step fed."""
        return bool(self._stalls) and self._stalls[-1].open

    @property
    def since(self) -> float | None:
        """Start of the stall open at the last step fed (None when there is none)."""
        return self._stalls[-1].start if self.stalled else None

    def update(self, t: float, error: float, speeds: ArrayLike, held: Held, *,
               driven: bool = False) -> None:
        """Feed one step.

        Parameters
        ----------
        t : float
            Time (s), increasing from call to call.
        error : float
            Formation error at ``t`` (docs/paper.md §5; ``inf`` and ``nan`` never improve).
        speeds : array_like of float, (n,)
            Agent speeds ``|v|``.
        held : Held
            Pairs held at a barrier at ``t`` (:func:`held_pairs`).
        driven : bool
            A leader's reference moves at ``t`` (its velocity or acceleration is not 0).
        """
        if not t > self._t:
            raise ValueError(f"stall detector times must increase: got t = {t!r} after "
                             f"{self._t!r}")
        if held:
            self._held_t, self._last_held = t, held
        elif self._held_t == self._t:
            self._released = t
        self._t = t
        error = float(error)
        error = error if math.isfinite(error) else math.inf
        settled = error < self.tolerance
        if driven:  # the leaders set the pace: start the windows again
            for q in (self._steps, self._last, *self._lows):
                q.clear()
        if settled or driven:
            self._above = math.inf
        elif self._above == math.inf:  # a new stretch above the tolerance
            self._above = t
        v = np.asarray(speeds, float)
        # v.mean() and v.max(), without their Python wrappers: the same reductions
        self._steps.append((t, error, float(np.add.reduce(v) / v.size) if v.size else 0.0,
                            float(np.maximum.reduce(v, initial=0.0))))
        windows = self._windows(t, error)
        barrier = self._held_t >= t - self.window - self._slack
        self.last_windows = windows if barrier and not (settled or driven) else 0.0
        self.most_windows = max(self.most_windows, self.last_windows)
        if self.last_windows > self.horizon:
            self._hold(t, held)
        elif self.stalled:
            last = self._stalls[-1]
            last.open = False
            last.end = t if barrier else self._released

    def _windows(self, t: float, error: float) -> float:
        """Windows the error's low needs, at the pace from the window before to the last,
        to reach the tolerance (0 until both windows are full within the stretch above the
        tolerance, or while the low falls as fast as the linear loop's slowest mode; see
        the module)."""
        _push(self._lows[1], t, error)
        self._last.append((t, error))
        edge = t - self.window + self._slack
        while self._last[0][0] <= edge:  # from the last window to the one before
            t0, e0 = self._last.popleft()
            _push(self._lows[0], t0, e0)
        for lows, start in zip(self._lows, (edge - self.window, edge), strict=True):
            while lows and lows[0][0] <= start:
                lows.popleft()
        edge -= self.window
        while len(self._steps) > 1 and self._steps[1][0] <= edge:
            self._steps.popleft()
        if not (self._above <= self._steps[0][0] <= edge and self._lows[0]):
            return 0.0
        before, low = self._lows[0][0][1], self._lows[1][0][1]
        if not low < before:  # no lower than in the window before
            return math.inf
        fall = math.log(before / low)
        if fall >= self.decay_rate * self.window:
            return 0.0
        return math.log(low / self.tolerance) / fall

    def _hold(self, t: float, held: Held) -> None:
        last = self._stalls[-1] if self._stalls else None
        # the window's start, or the first step since which the error is above tolerance
        start, e0, mean0, max0 = next((s for s in self._steps if s[0] >= self._above),
                                      self._steps[-1])
        if last is None or not (last.open or start <= last.end):
            last = _Stall(start, e0, mean0, max0)
            self._stalls.append(last)
            last.open = False
        if not last.open:  # (re)opened: the pairs that held it before this step
            last.add(self._last_held)
        last.open = True
        last.end = t
        last.add(held)

    def stalls(self) -> list[Stall]:
        """Every stall so far as a plain dict (``summary.json``'s ``stalls``).

        Keys: ``start`` (s, the start of the two windows in which it was first seen, or of
        the error's stretch above the tolerance when later), ``end`` (s,
        see the module docstring), ``ongoing`` (still open at the last step fed), ``kind``
        (the kinds of held pairs joined by ``+``, from :data:`KINDS`), ``pairs`` (per kind,
        the pairs held at some step of the stall, at most :data:`MAX_PAIRS`), ``pair_counts``,
        ``error`` (formation error at the start) and ``speed`` (``mean`` and ``max`` agent
        speed at the start).
        """
        return [s.as_dict() for s in self._stalls]


def _push(lows: deque[tuple[float, float]], t: float, error: float) -> None:
    """Append a step to a sliding minimum (increasing errors, oldest first)."""
    while lows and lows[-1][1] >= error:
        lows.pop()
    lows.append((t, error))


def stall_detector(setup: Setup, decay_rate: float = math.inf) -> StallDetector:
    """A :class:`StallDetector` for a run of ``setup``: the window from
    ``expect.stall_window``, settled below ``expect.settle_tolerance``, with the linear
    loop's slowest decay rate ``decay_rate`` (``Prediction.decay_rate``)."""
    return StallDetector(setup.expect.stall_window, tolerance=setup.expect.settle_tolerance,
                         decay_rate=decay_rate)
