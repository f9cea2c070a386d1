"""Reference trajectories for the leaders of leader-follower mode (docs/paper.md §3).

A trajectory maps time to a reference position, velocity and acceleration (complex, world
frame), which ``controllers.formation.leader_tracking`` turns into the leader's control.
``reference`` accepts a float or an array of times and broadcasts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Linear", "Trajectory", "Waypoints"]

Reference = tuple[complex | NDArray[np.complex128], ...]


@runtime_checkable
class Trajectory(Protocol):
    """Anything with ``reference(t) -> (p, v, a)``."""

    def reference(self, t: ArrayLike) -> Reference:
        """Reference position, velocity and acceleration at time(s) ``t``."""
        ...


def _out(x: NDArray[np.complex128]) -> complex | NDArray[np.complex128]:
    return complex(x) if x.ndim == 0 else x


def _times(t: ArrayLike) -> NDArray[np.float64]:
    t = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(t)):
        raise ValueError("trajectory time must be finite")
    return t


@dataclass(frozen=True)
class Linear:
    """Constant velocity from ``p0`` (the leader's initial position): ``p0 + velocity t``.

    Parameters
    ----------
    p0 : complex
        Position at ``t = 0``.
    velocity : complex
        Constant velocity.
    """

    p0: complex
    velocity: complex

    def __post_init__(self) -> None:
        for name in ("p0", "velocity"):
            value = complex(getattr(self, name))
            if not np.isfinite(value):
                raise ValueError(f"Linear.{name} must be finite, got {value!r}")
            object.__setattr__(self, name, value)

    def reference(self, t: ArrayLike) -> Reference:
        """Reference ``(p, v, a)`` at time(s) ``t``.

        Parameters
        ----------
        t : float or array_like of float
            Time(s) in seconds.

        Returns
        -------
        p, v, a : complex or numpy.ndarray of complex
            Position ``p0 + velocity t``, velocity, zero acceleration (shape of ``t``).
        """
        t = _times(t)
        p = self.p0 + self.velocity * t
        v = np.full(t.shape, self.velocity, dtype=complex)
        a = np.zeros(t.shape, dtype=complex)
        return _out(np.asarray(p, complex)), _out(v), _out(a)


@dataclass(frozen=True)
class Waypoints:
    """Waypoints ``(t_k, x_k, y_k)`` joined by smoothstep segments.

    Between ``t_k`` and ``t_{k+1}`` the reference moves along the straight segment with
    ``s(u) = 3u^2 - 2u^3``, ``u = (t - t_k) / (t_{k+1} - t_k)``: it stops at every
    waypoint, so position and velocity are continuous (the acceleration jumps at
    waypoints). Before the first time it holds the first point, after the last time the
    last point (velocity and acceleration 0).

    Parameters
    ----------
    points : array_like of float, shape (K, 3)
        Rows ``(t, x, y)``, ``K >= 1``, times strictly increasing.
    """

    points: NDArray[np.float64] = field(repr=False)

    def __post_init__(self) -> None:
        pts = np.array(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 1:
            raise ValueError(f"Waypoints needs rows (t, x, y), got shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("Waypoints must be finite")
        if np.any(np.diff(pts[:, 0]) <= 0):
            raise ValueError("Waypoints times must be strictly increasing")
        pts.flags.writeable = False
        object.__setattr__(self, "points", pts)

    def __repr__(self) -> str:
        t = self.points[:, 0]
        return f"Waypoints({t.size} points, t = {t[0]:g} .. {t[-1]:g})"

    @property
    def times(self) -> NDArray[np.float64]:
        """Waypoint times ``t_k``."""
        return self.points[:, 0]

    @property
    def positions(self) -> NDArray[np.complex128]:
        """Waypoint positions ``x_k + i y_k``."""
        return self.points[:, 1] + 1j * self.points[:, 2]

    def reference(self, t: ArrayLike) -> Reference:
        """Reference ``(p, v, a)`` at time(s) ``t``.

        Parameters
        ----------
        t : float or array_like of float
            Time(s) in seconds.

        Returns
        -------
        p, v, a : complex or numpy.ndarray of complex
            Position, velocity and acceleration (shape of ``t``).
        """
        t = _times(t)
        tk, pk = self.times, self.positions
        if tk.size == 1:
            p = np.full(t.shape, pk[0], dtype=complex)
            zero = np.zeros(t.shape, dtype=complex)
            return _out(p), _out(zero), _out(zero.copy())
        k = np.clip(np.searchsorted(tk, t, side="right") - 1, 0, tk.size - 2)
        span = tk[k + 1] - tk[k]
        u = np.clip((t - tk[k]) / span, 0.0, 1.0)
        inside = (t > tk[0]) & (t < tk[-1])
        d = pk[k + 1] - pk[k]
        s = u * u * (3.0 - 2.0 * u)
        ds = np.where(inside, 6.0 * u * (1.0 - u), 0.0) / span
        dds = np.where(inside, 6.0 - 12.0 * u, 0.0) / span**2
        p = pk[k] + d * s
        return _out(np.asarray(p, complex)), _out(d * ds), _out(d * dds)
