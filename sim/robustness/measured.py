"""The measured latency margin: where the fitted growth rate of the deviation from the
formation changes sign across latency levels (docs/robustness.md, "Measured margin").

Near the margin the loop grows or decays at a few thousandths per second, so whether a run
"reaches the formation" blurs over a wide band of latencies. The growth rate itself does
not: each level runs the scenario under the formation law alone (``nominal``: no safety
term, the linear loop) with a fixed ``comms.latency``, and the slope of
``log |L_s p(t)|`` over the second half of the run is its rate. The measured margin is the
zero crossing of the rate between the last decaying and the first growing level.

``python -m sim.robustness.measured FILE START:STOP:COUNT`` prints the rates and the
crossing beside the predicted margins.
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

from controllers.delay import DelayMargin, delay_margin
from sim.pipeline.simulation import Simulation
from sim.scenario import ScenarioWarning, Setup, load
from sim.scenario.controller import ControllerSpec
from sim.scenario.disturbances import Comms, Disturbances

__all__ = ["FIT_FROM", "Measured", "growth_rate", "measure", "zero_crossing"]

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
    """Fitted growth rates per latency level and their zero crossing, beside the
    prediction.

    Attributes
    ----------
    levels, rates : tuple of float
        Latencies (s) and the fitted growth rates (1/s) of ``|L_s p|``.
    margin : float or None
        :func:`zero_crossing` of them (s).
    predicted : DelayMargin
        The predicted margins of the same law at the same dt and substeps.
    """

    levels: tuple[float, ...]
    rates: tuple[float, ...]
    margin: float | None
    predicted: DelayMargin

    def lines(self) -> list[str]:
        """One line per level, then the measured and predicted margins."""
        out = [f"latency {x:.4g} s: growth rate {r:+.5f} /s"
               for x, r in zip(self.levels, self.rates, strict=True)]
        m = "none in the range" if self.margin is None else f"{self.margin:.4g} s"
        p = self.predicted
        out.append(f"measured margin: {m}; predicted: sampled {p.sampled} s, "
                   f"continuous {p.continuous:.4g} s")
        return out


def _at_latency(setup: Setup, latency: float) -> Setup:
    """``setup`` under the formation law alone with a fixed comms latency, nothing else."""
    return dataclasses.replace(setup, controller=ControllerSpec(kind="nominal"),
                               disturbances=Disturbances(comms=Comms(latency=latency)))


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


def measure(setup: Setup, levels: Sequence[float]) -> Measured:
    """Run ``setup`` at each latency level (formation law alone) and fit the rates."""
    if not levels or any(not math.isfinite(x) or x < 0 for x in levels):
        raise ValueError(f"latency levels {list(levels)} must be finite seconds >= 0")
    rates = tuple(_rate(_at_latency(setup, float(x))) for x in levels)
    return Measured(tuple(float(x) for x in levels), rates, zero_crossing(levels, rates),
                    delay_margin(setup.law, setup.dt, setup.substeps))


def _levels(text: str) -> list[float]:
    start, stop, count = text.split(":")
    return [float(x) for x in np.linspace(float(start), float(stop), int(count))]


def _main(argv: Sequence[str]) -> int:
    if len(argv) != 2:
        print("usage: python -m sim.robustness.measured FILE START:STOP:COUNT", file=sys.stderr)
        return 2
    for line in measure(load(argv[0]).build(), _levels(argv[1])).lines():
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
