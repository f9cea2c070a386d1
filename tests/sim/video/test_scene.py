"""What the renderer is given: Scene validation, and the palette and outlines it draws with."""

from __future__ import annotations

import numpy as np
import pytest

from sim.video.colours import agent_colours, link_colour
from sim.video.scene import Scene
from sim.video.shapes import rounded_box


def test_scene_validation_messages(make_scene):
    scene, _ = make_scene()
    with pytest.raises(ValueError, match="camera"):
        Scene(**{**scene.__dict__, "camera": "orbit"})
    with pytest.raises(ValueError, match="colours"):
        Scene(**{**scene.__dict__, "colours": agent_colours(2)})
    with pytest.raises(ValueError, match="bounds"):
        Scene(**{**scene.__dict__, "bounds": (0, 0, 0, 1)})


def test_helpers():
    assert link_colour(1.0, 3.0, 4.0) == (44, 160, 70)
    assert link_colour(4.0, 3.0, 4.0) == link_colour(9.0, 3.0, 4.0) == (215, 35, 40)
    assert len(set(map(tuple, agent_colours(30)))) == 30
    # the avoidance outline is at distance R_a from the box everywhere
    z = rounded_box(1.2, 0.7, 0.6)
    dx = np.maximum(np.abs(z.real) - 0.6, 0)
    dy = np.maximum(np.abs(z.imag) - 0.35, 0)
    assert np.allclose(np.hypot(dx, dy), 0.6)
