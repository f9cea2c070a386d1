"""The sampled map of controllers.dynamics (which controllers.delay analyses) models pymunk
exactly: under a control held over dt, m substeps (chipmunk moves the positions with the
velocities a substep starts from, then the velocities) give p+ = p + dt v + c dt^2 u,
v+ = v + dt u with c = (m - 1) / (2 m)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.dynamics import HoldMap
from controllers.sensing import Rectangles
from sim.world.space import World


@pytest.mark.parametrize("substeps", [1, 4, 10])
def test_held_control_moves_the_bodies_as_the_map_says(substeps):
    n, dt = 4, 0.01
    rng = np.random.default_rng(substeps)
    p = 10.0 * np.arange(n) + 0j  # far apart: no contact
    v = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    world = World(p, np.zeros(n), v, np.full(n, 0.6), np.full(n, 0.3), np.full(n, 2.0),
                  Rectangles(), clearance_radius=0.5)
    hold = HoldMap(dt, substeps)
    c_v_first = (substeps + 1) / (2 * substeps)  # semi-implicit Euler: the wrong model
    q = p.copy()
    worst = other = 0.0
    for _ in range(50):
        u = rng.standard_normal(n) + 1j * rng.standard_normal(n)
        world.step(u, dt, substeps)
        q = q + dt * v + c_v_first * dt * dt * u
        p, v = hold(p, v, u)
        p_w, _, v_w, _ = world.state()
        worst = max(worst, float(np.abs(p_w - p).max()), float(np.abs(v_w - v).max()))
        other = max(other, float(np.abs(p_w - q).max()))
    assert worst < 1e-12
    assert other > 1e-5  # negative control
