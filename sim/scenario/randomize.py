"""Draws of a scenario's ``randomize:`` block (Monte-Carlo perturbations of one scenario).

The block is validated by the models of :mod:`sim.scenario.randomize_spec`; this module
samples it. Every draw comes from the generator it is given, in a fixed order (position,
velocity, heading, size, then the gains sorted by name), so one seed gives one draw,
whatever the order of the keys in the file. An absent entry consumes no random numbers.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from sim.scenario.randomize_spec import NormalDist, RandomizeSpec, UniformDist

__all__ = ["Draw", "draw", "magnitudes", "sample"]


def sample(dist: NormalDist | UniformDist, rng: np.random.Generator,
           shape: tuple[int, ...]) -> NDArray[np.float64]:
    """Sample one distribution of the ``randomize:`` block.

    Parameters
    ----------
    dist : NormalDist or UniformDist
        ``{dist: normal, sigma, mean, clip}``: ``mean + sigma z``, then clipped to ``clip``
        when given; ``{dist: uniform, low, high}``: uniform on ``[low, high)``.
    rng : numpy.random.Generator
        Source of randomness.
    shape : tuple of int
        Shape of the sample.

    Returns
    -------
    numpy.ndarray of float
        The sample.
    """
    if isinstance(dist, NormalDist):
        x = dist.mean + dist.sigma * rng.standard_normal(shape)
        if dist.clip is not None:
            x = np.clip(x, dist.clip[0], dist.clip[1])
        return x
    return rng.uniform(dist.low, dist.high, shape)


@dataclass(frozen=True)
class Draw:
    """One draw of a ``randomize:`` block for ``n`` agents.

    Attributes
    ----------
    position : numpy.ndarray of complex, shape (n,)
        Added to the initial positions (independent per agent and per axis).
    velocity : numpy.ndarray of complex, shape (n,)
        Added to the initial velocities (per agent, per axis).
    heading : numpy.ndarray of float, shape (n,)
        Added to the initial headings (per agent).
    size : numpy.ndarray of float, shape (n, 2)
        Factors on ``(l, w)`` (per agent, per dimension); 1 when not randomized.
    gains : Mapping[str, float]
        Gains that replace the scenario's values (name -> value).
    """

    position: NDArray[np.complex128]
    velocity: NDArray[np.complex128]
    heading: NDArray[np.float64]
    size: NDArray[np.float64]
    gains: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def identity(cls, n: int) -> Draw:
        """The draw that changes nothing."""
        return cls(np.zeros(n, complex), np.zeros(n, complex), np.zeros(n), np.ones((n, 2)), {})


def draw(spec: RandomizeSpec, n: int, rng: np.random.Generator) -> Draw:
    """Draw the perturbations of one randomized run.

    Parameters
    ----------
    spec : RandomizeSpec
        The validated ``randomize:`` block.
    n : int
        Number of agents.
    rng : numpy.random.Generator
        Source of randomness; consumed in a fixed order.

    Returns
    -------
    Draw
        The perturbations; the caller checks the resulting scenario and redraws when it is
        invalid.
    """
    base = Draw.identity(n)
    position, velocity, heading, size = base.position, base.velocity, base.heading, base.size
    if spec.position is not None:
        xy = sample(spec.position, rng, (n, 2))
        position = xy[:, 0] + 1j * xy[:, 1]
    if spec.velocity is not None:
        xy = sample(spec.velocity, rng, (n, 2))
        velocity = xy[:, 0] + 1j * xy[:, 1]
    if spec.heading is not None:
        heading = sample(spec.heading, rng, (n,))
    if spec.size is not None:
        size = sample(spec.size, rng, (n, 2))
    gains: dict[str, float] = {
        name: float(sample(spec.gains[name], rng, ())) for name in sorted(spec.gains)
    }
    return Draw(position, velocity, heading, size, gains)


def magnitudes(spec: RandomizeSpec, d: Draw) -> dict[str, float]:
    """What a draw changed, as flat scalars (``Setup.drawn``, the summary's ``"drawn"``).

    Parameters
    ----------
    spec : RandomizeSpec
        The block ``d`` was drawn from: only its entries are reported.
    d : Draw
        The accepted draw.

    Returns
    -------
    dict of str to float
        For each perturbation in the block, the RMS and the largest magnitude over the
        agents: ``position_rms``, ``position_max`` (|dp|), ``velocity_rms``,
        ``velocity_max`` (|dv|), ``heading_rms``, ``heading_max`` (|dphi|), ``size_rms``,
        ``size_max`` (|factor - 1|, over both dimensions); then each drawn gain by its name.
    """
    deltas = {"position": d.position, "velocity": d.velocity, "heading": d.heading,
              "size": d.size - 1.0}
    out: dict[str, float] = {}
    for name, delta in deltas.items():
        if getattr(spec, name) is not None:
            size = np.abs(delta)
            out[f"{name}_rms"] = float(np.sqrt(np.mean(size**2)))
            out[f"{name}_max"] = float(np.max(size))
    out.update(d.gains)
    return out
