"""The ``randomize:`` block: distributions of the per-run perturbations (Monte-Carlo).

:mod:`sim.scenario.randomize` samples it.
"""

from __future__ import annotations

from typing import Annotated, Literal

from annotated_types import Ge, Le
from pydantic import Field, Strict, model_validator

from sim.scenario.errors import fail
from sim.scenario.fields import Model, NonNeg, Num

__all__ = ["Dist", "GainName", "NormalDist", "RandomizeSpec", "UniformDist"]


class NormalDist(Model):
    """Normal distribution ``mean + sigma z``, optionally clipped."""

    dist: Literal["normal"] = Field(description="Distribution: normal.")
    sigma: NonNeg = Field(description="Standard deviation.")
    mean: Num = Field(0.0, description="Mean.")
    clip: tuple[Num, Num] | None = Field(None, description="[lo, hi]: draws are clipped to it.")

    @model_validator(mode="after")
    def _clip(self) -> NormalDist:
        if self.clip is not None and not self.clip[0] < self.clip[1]:
            raise fail(("clip",), list(self.clip), "[lo, hi] with lo < hi")
        return self


class UniformDist(Model):
    """Uniform distribution on ``[low, high)``."""

    dist: Literal["uniform"] = Field(description="Distribution: uniform.")
    low: Num = Field(description="Lower end.")
    high: Num = Field(description="Upper end, > low.")

    @model_validator(mode="after")
    def _order(self) -> UniformDist:
        if not self.low < self.high:
            raise fail(("high",), self.high, f"high > low ({self.low!r})")
        return self


Dist = Annotated[NormalDist | UniformDist, Field(discriminator="dist")]
GainName = Literal[
    "alpha", "mu1", "mu2", "mu3", "mu4", "r_a", "R_a", "r_m", "R_m", "eps", "delta",
    "leader_kp", "leader_kd",
]


class RandomizeSpec(Model):
    """Random perturbations of the scenario, drawn per run from the seed (Monte-Carlo)."""

    position: Dist | None = Field(None, description="Added to each position, per agent and axis.")
    velocity: Dist | None = Field(None, description="Added to each velocity, per agent and axis.")
    heading: Dist | None = Field(None, description="Added to each heading (rad), per agent.")
    size: Dist | None = Field(
        None, description="Factor on l and on w (independently per agent and dimension); "
        "needs a positive centre (normal: mean > 0, e.g. mean: 1)."
    )
    gains: dict[GainName, Dist] = Field(
        default_factory=dict, description="Gains drawn per run; a draw replaces the gain."
    )
    max_attempts: Annotated[int, Strict(), Ge(1), Le(10_000)] = Field(
        50, description="Draws tried until one gives a valid scenario (e.g. no overlap)."
    )

    @model_validator(mode="after")
    def _positive_size(self) -> RandomizeSpec:
        d = self.size
        if isinstance(d, NormalDist) and not d.mean > 0:
            raise fail(("size", "mean"), d.mean, "mean > 0 (a factor on l and w; e.g. mean: 1)")
        if isinstance(d, NormalDist) and d.clip is not None and not d.clip[1] > 0:
            raise fail(("size", "clip"), list(d.clip), "[lo, hi] with hi > 0")
        if isinstance(d, UniformDist) and not d.high > 0:
            raise fail(("size", "high"), d.high, "high > 0 (a factor on l and w)")
        return self
