"""The predicted robustness margins of a scenario, before it runs (docs/robustness.md).

:func:`margins` computes the message-latency margin of the scenario's law at its control
period and substeps (:func:`controllers.delay.delay_margin`) and the largest common compass
bias it tolerates (:func:`controllers.misalignment.misalignment_limit`), for up to
:data:`MAX_AGENTS` agents; :func:`summary` is ``prediction.delay_margin`` and
``prediction.misalignment`` of ``summary.json``, :func:`lines` what ``rectform validate
--margins`` prints, and :func:`latency_message` / :func:`warn_latency` the warning for a
latency beyond half the margin.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from controllers.delay import DelayMargin, delay_margin
from controllers.misalignment import misalignment_limit
from sim.scenario import ScenarioWarning

if TYPE_CHECKING:  # pragma: no cover
    from sim.scenario import Setup

__all__ = ["MAX_AGENTS", "LatencyMarginWarning", "Margins", "comms_latency", "latency_message",
           "lines", "margins", "summary", "warn_latency", "warn_setup"]

#: Largest team the margins are computed for (one eigenvalue problem of size n - 2 per
#: sweep sample; docs/performance.md has the cost).
MAX_AGENTS = 500
#: A latency above this fraction of the margin is warned about.
LATENCY_FRACTION = 0.5


class LatencyMarginWarning(ScenarioWarning):
    """The scenario's message latency exceeds half the predicted latency margin."""


@dataclass(frozen=True)
class Margins:
    """What :func:`margins` predicts (None above :data:`MAX_AGENTS` agents).

    Attributes
    ----------
    delay : DelayMargin or None
        The latency margins (continuous and sampled, s).
    bias : tuple of float or None
        The least common compass bias (rad) that destabilises the loop, for ``+theta`` and
        ``-theta`` (``inf``: none up to pi).
    skipped : str
        Why nothing was computed, else empty.
    """

    delay: DelayMargin | None
    bias: tuple[float, float] | None
    skipped: str = ""


#: Margins already computed in this process, by law and timing (the runs of a sweep share
#: them); at most :data:`_CACHED` are kept.
_CACHE: dict[tuple[Any, ...], Margins] = {}
_CACHED = 16


def _key(setup: Setup) -> tuple[Any, ...]:
    law = setup.law
    arrays = (law.beta, law.sensing, law.s, law.comm, law.a, law.leaders)
    return (*(x.tobytes() for x in arrays), law.alpha, setup.dt, setup.substeps)


def margins(setup: Setup) -> Margins:
    """The margins of ``setup``'s law at its ``dt`` and ``substeps`` (computed once per
    process for a law and timing)."""
    law = setup.law
    if law.n > MAX_AGENTS:
        return Margins(None, None, f"not computed above {MAX_AGENTS} agents (n = {law.n})")
    key = _key(setup)
    if key not in _CACHE:
        if len(_CACHE) >= _CACHED:
            _CACHE.clear()
        _CACHE[key] = Margins(delay_margin(law, setup.dt, setup.substeps),
                              (misalignment_limit(law, 1.0), misalignment_limit(law, -1.0)))
    return _CACHE[key]


def comms_latency(setup: Setup) -> float | None:
    """The scenario's fixed message latency (s): None without one, or when it is drawn per
    message (a range: the margin is for a constant latency only)."""
    d = setup.disturbances
    if d is None or isinstance(d.comms.latency, tuple) or not d.comms.latency:
        return None
    return float(d.comms.latency)


def warn_setup(setup: Setup, m: Margins, stacklevel: int = 2) -> None:
    """:func:`warn_latency` for ``setup``'s fixed comms latency, when it has one."""
    latency = comms_latency(setup)
    if latency is not None and m.delay is not None:
        warn_latency(latency, m.delay, stacklevel + 1)


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def summary(m: Margins) -> dict[str, Any]:
    """``{"delay_margin": ..., "misalignment": ...}`` for summary.json's ``prediction``.

    ``delay_margin`` is :meth:`~controllers.delay.DelayMargin.as_dict` (``continuous``,
    ``sampled`` in seconds, ``steps``, the rounding rule); ``misalignment`` holds the least
    destabilising common bias (rad) each way. Both None, with ``skipped``, above
    :data:`MAX_AGENTS`.
    """
    if m.delay is None or m.bias is None:
        return {"delay_margin": None, "misalignment": None, "margins_skipped": m.skipped}
    return {"delay_margin": m.delay.as_dict(),
            "misalignment": {"common_bias_limit": [_finite(b) for b in m.bias],
                             "model": "sensed relative positions rotated by -theta_i"}}


def _s(x: float | None) -> str:
    return "none (stable for every latency)" if x is None or not math.isfinite(x) \
        else f"{x:.4g} s"


def lines(m: Margins) -> list[str]:
    """What ``rectform validate --margins`` prints, one line per margin."""
    if m.delay is None or m.bias is None:
        return [f"margins: {m.skipped}"]
    d = m.delay
    if d.sampled is None:
        sampled = d.note
    elif d.steps is None:
        sampled = _s(d.sampled)
    else:
        sampled = (f"{_s(d.sampled)} ({d.steps} steps of dt = {d.dt:g} s, {d.substeps} "
                   "substeps; a latency L waits round(L / dt) steps, halves up)")
    bias = ", ".join(f"{sign}theta: " + ("none up to pi" if not math.isfinite(b)
                                         else f"{b:.4g} rad")
                     for sign, b in zip("+-", m.bias, strict=True))
    return [f"latency margin: continuous {_s(d.continuous)}"
            + (f" (crossing at {d.frequency:.4g} rad/s)" if math.isfinite(d.frequency) else ""),
            f"latency margin: sampled {sampled}",
            f"compass misalignment: the least common bias that destabilises the loop, {bias}"]


def latency_message(latency: float, margin: DelayMargin) -> str | None:
    """The warning for a message latency beyond half the margin, None when within it.

    The sampled margin (what rectform runs) is used when it was computed, else the
    continuous one.
    """
    ref = margin.sampled if margin.sampled is not None else margin.continuous
    if not math.isfinite(ref) or latency <= LATENCY_FRACTION * ref:
        return None
    beyond = ("beyond the margin: the linear loop diverges" if latency > ref else
              "the loop's decay slows to 0 at the margin")
    return (f"comms latency {latency:g} s exceeds half the predicted latency margin "
            f"{ref:.4g} s ({beyond}); raise alpha or cut the latency")


def warn_latency(latency: float, margin: DelayMargin, stacklevel: int = 2) -> None:
    """Issue :func:`latency_message` as a :class:`LatencyMarginWarning` when there is one."""
    text = latency_message(latency, margin)
    if text is not None:
        warnings.warn(LatencyMarginWarning(text), stacklevel=stacklevel + 1)
