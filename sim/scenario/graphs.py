"""The desired formation beta and the two graphs of the law: sensing and communication."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated

from annotated_types import MinLen
from pydantic import BaseModel, Field, model_validator

from sim.scenario.errors import fail
from sim.scenario.fields import Count, Index, Int, Model, Pos, Size, Vec2, Weights

__all__ = ["CommunicationSpec", "FormationGridSpec", "FormationSpec", "PolygonSpec",
           "SensingSpec"]


def _exactly_one(model: BaseModel, names: Sequence[str]) -> None:
    given = [k for k in names if getattr(model, k) is not None]
    if len(given) != 1:
        raise fail((), {k: getattr(model, k) for k in given} if given else None,
                   "exactly one of " + ", ".join(names))


class PolygonSpec(Model):
    """Regular n-gon: ``beta_k = radius exp(2 pi i k / n)``."""

    radius: Pos = Field(description="Circumradius of the polygon.")


class FormationGridSpec(Model):
    """Grid: ``beta_k = (k mod cols) sx + i (k div cols) sy``."""

    cols: Count = Field(description="Points per row.")
    spacing: Size = Field(description="[sx, sy]: column and row spacing.")


class FormationSpec(Model):
    """The desired formation beta (one point per agent): exactly one of the three forms."""

    points: Annotated[list[Vec2], MinLen(1)] | None = Field(
        None, description="beta given point by point: [[x, y], ...], distinct, one per agent."
    )
    polygon: PolygonSpec | None = Field(None, description="A regular n-gon, n = agent count.")
    grid: FormationGridSpec | None = Field(None, description="A grid of n points.")

    @model_validator(mode="after")
    def _one(self) -> FormationSpec:
        _exactly_one(self, ("points", "polygon", "grid"))
        return self


class BisectionSpec(Model):
    """The bisection graph of a lattice (controllers/bisection.py)."""

    cols: Count = Field(description="Agents per row of the lattice (agent k in row k div cols); "
                        "the agent count must be a multiple of it, with at least 2 rows.")


class SensingSpec(Model):
    """The directed sensing graph (row ``(i, j)``: agent i measures agent j): exactly one form."""

    in_neighbours: list[list[Index]] | None = Field(
        None, description="One list per agent: the agents it senses (N_i+)."
    )
    edges: list[tuple[Index, Index]] | None = Field(
        None, description="Edges [i, j]: agent i senses agent j."
    )
    circulant: Annotated[list[Int], MinLen(1)] | None = Field(
        None, description="Offsets o: N_i+ = {(i + o) mod n}."
    )
    bisection: BisectionSpec | None = Field(
        None, description="A lattice's hierarchical graph: the first row's ends are the roots, "
        "every other agent senses the two ends of the interval it bisects (at most 2 "
        "in-neighbours, O(log n) hops)."
    )

    @model_validator(mode="after")
    def _one(self) -> SensingSpec:
        _exactly_one(self, ("in_neighbours", "edges", "circulant", "bisection"))
        return self


class CommunicationSpec(Model):
    """The undirected communication graph of the velocity consensus (weights a_ij > 0)."""

    edges: list[tuple[Index, Index]] | None = Field(
        None, description="Undirected pairs [i, j]; default: the undirected closure of sensing."
    )
    weights: Weights = Field(
        1.0, description="a_ij: one number for every pair, or one per listed edge."
    )

    @model_validator(mode="after")
    def _lengths(self) -> CommunicationSpec:
        if isinstance(self.weights, list):
            if self.edges is None:
                raise fail(("weights",), self.weights,
                           "a single number when edges are not listed")
            if len(self.weights) != len(self.edges):
                raise fail(("weights",), self.weights,
                           f"one weight per edge ({len(self.edges)} numbers) or one number")
        return self
