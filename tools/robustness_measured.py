"""The measured latency margin and compass-bias limit: where the fitted growth rate of the
deviation from the formation changes sign across levels (docs/robustness.md, "Measured").

Near the margin the loop grows or decays at a few thousandths per second, so whether a run
"reaches the formation" blurs over a wide band of latencies. The growth rate itself does
not: each level runs the scenario under the formation law alone (``nominal``: no safety
term, the linear loop) with only that disturbance, a fixed ``comms.latency`` (s) or a
common ``sensing.heading_bias`` (rad, every agent alike), and the slope of
``log |L_s p(t)|`` over the second half of the run is its rate. The measured limit is the
zero crossing of the rate between the last decaying and the first growing level.

``python -m tools.robustness_measured FILE latency|bias START:STOP:COUNT`` prints the rates
and the crossing beside the prediction.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from controllers.delay import delay_margin
from controllers.misalignment import misalignment_limit
from sim.pipeline.simulation import Simulation
from sim.scenario import ScenarioWarning, Setup, load
from sim.scenario.controller import ControllerSpec
from sim.scenario.disturbances import Comms, Disturbances, Sensing

__all__ = ["FIT_FROM", "KINDS", "Measured", "growth_rate", "measure", "zero_crossing"]

#: The rate is fitted over ``t >= FIT_FROM * duration`` (the faster modes have died out).
FIT_FROM = 0.5


def growth_rate(t: ArrayLike, deviation: ArrayLike, start: float) -> float:
    """Least-squares slope (1/s) of ``log deviation`` over ``t >= start``.

    Raises
    ------
    ValueError
        Fewer than 2 samples there, or a deviation that is not positive and finite.
    """
    t, d = np.asarray(t, float), np.asarray(deviation, float)
    keep = t >= start
    if np.count_nonzero(keep) < 2:
        raise ValueError(f"fewer than 2 samples at t >= {start:g} s to fit a growth rate")
    if not np.all(np.isfinite(d[keep]) & (d[keep] > 0)):
        raise ValueError("the deviation must be positive and finite to fit a growth rate")
    return float(np.polyfit(t[keep], np.log(d[keep]), 1)[0])


def zero_crossing(levels: Sequence[float], rates: Sequence[float]) -> float | None:
    """The first level where ``rates`` turn from negative to non-negative, interpolated
    linearly; None when they never do (the first level, when they never were negative)."""
    for k in range(1, len(levels)):
        r0, r1 = rates[k - 1], rates[k]
        if r0 < 0 <= r1:
            return float(levels[k - 1] + (levels[k] - levels[k - 1]) * (-r0) / (r1 - r0))
    return None if not rates or rates[0] < 0 else float(levels[0])


@dataclass(frozen=True)
class Measured:
    """Fitted growth rates per level and their zero crossing, beside the prediction.

    Attributes
    ----------
    kind : str
        ``"latency"`` (levels in s) or ``"bias"`` (a common compass bias, rad).
    levels, rates : tuple of float
        The levels and the fitted growth rates (1/s) of ``|L_s p|``.
    limit : float or None
        :func:`zero_crossing` of them.
    predicted : dict of str to float or None
        latency: ``sampled`` and ``continuous`` margins (s) of the same law at the same
        dt and substeps; bias: ``common_bias``, the least destabilising common bias (rad).
    """

    kind: str
    levels: tuple[float, ...]
    rates: tuple[float, ...]
    limit: float | None
    predicted: dict[str, float | None]

    def lines(self) -> list[str]:
        """One line per level, then the measured and the predicted limits."""
        unit = "s" if self.kind == "latency" else "rad"
        out = [f"{self.kind} {x:.4g} {unit}: growth rate {r:+.5f} /s"
               for x, r in zip(self.levels, self.rates, strict=True)]
        m = "none in the range" if self.limit is None else f"{self.limit:.4g} {unit}"
        p = ", ".join(f"{k} {v:.4g} {unit}" if v is not None else f"{k} none"
                      for k, v in self.predicted.items())
        out.append(f"measured: {m}; predicted: {p}")
        return out


#: What :func:`measure` varies: the disturbance block at a level.
KINDS = ("latency", "bias")


def _at(setup: Setup, kind: str, level: float) -> Setup:
    """``setup`` under the formation law alone with that one disturbance at ``level``."""
    d = (Disturbances(comms=Comms(latency=level)) if kind == "latency" else
         Disturbances(sensing=Sensing(heading_bias=[level] * setup.n)))
    return dataclasses.replace(setup, controller=ControllerSpec(kind="nominal"),
                               disturbances=d)


def _rate(setup: Setup) -> float:
    with warnings.catch_warnings():  # beyond the margin the latency warning is the point
        warnings.simplefilter("ignore", ScenarioWarning)
        sim = Simulation(setup)
    while not sim.done:
        sim.step()
    traj = sim.trajectory()
    L = np.asarray(setup.law.L_s)
    deviation = np.abs(np.asarray(traj["p"]) @ L.T)
    return growth_rate(traj["t"], np.linalg.norm(deviation, axis=1), FIT_FROM * setup.duration)


def _predicted(setup: Setup, kind: str) -> dict[str, float | None]:
    if kind == "bias":
        return {"common_bias": misalignment_limit(setup.law, 1.0)}
    m = delay_margin(setup.law, setup.dt, setup.substeps)
    return {"sampled": m.sampled, "continuous": m.continuous}


def measure(setup: Setup, levels: Sequence[float], kind: str = "latency") -> Measured:
    """Run ``setup`` at each level of ``kind`` (formation law alone) and fit the rates."""
    if kind not in KINDS:
        raise ValueError(f"kind {kind!r}: allowed: {', '.join(KINDS)}")
    if not levels or any(not math.isfinite(x) or x < 0 for x in levels):
        raise ValueError(f"levels {list(levels)} must be finite and >= 0")
    rates = tuple(_rate(_at(setup, kind, float(x))) for x in levels)
    return Measured(kind, tuple(float(x) for x in levels), rates,
                    zero_crossing(levels, rates), _predicted(setup, kind))


def _levels(text: str) -> list[float]:
    start, stop, count = text.split(":")
    return [float(x) for x in np.linspace(float(start), float(stop), int(count))]


def _main(argv: Sequence[str]) -> int:
    if len(argv) != 3 or argv[1] not in KINDS:
        print("usage: python -m tools.robustness_measured FILE latency|bias START:STOP:COUNT",
              file=sys.stderr)
        return 2
    for line in measure(load(argv[0]).build(), _levels(argv[2]), argv[1]).lines():
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
