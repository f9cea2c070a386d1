"""The composite control law, eq. (3) / eq. (6): a_i = u_if + u_ic + u_ia."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class SafetyGains:
    """Parameters of the avoidance (eq. 5) and maintenance (eq. 7) terms (SPEC §4).

    Distances are signed rectangle distances ``sd`` (SPEC §2). ``eps`` is the boundary layer
    of ``sgn_eps`` (0 = the paper's sgn); ``delta`` keeps the barriers away from their poles.
    """

    r_a: float
    R_a: float
    mu1: float
    mu3: float
    r_m: float
    R_m: float
    mu2: float
    mu4: float
    eps: float = 0.0
    delta: float = 1e-3
    avoidance: bool = True
    maintenance: bool = True


@dataclass(frozen=True)
class Rectangles:
    """Static rectangles (obstacles): centres (complex), headings, lengths, widths."""

    c: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    phi: np.ndarray = field(default_factory=lambda: np.zeros(0))
    l: np.ndarray = field(default_factory=lambda: np.zeros(0))  # noqa: E741
    w: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __len__(self) -> int:
        return len(self.c)
