"""Two openings side by side (the tower's door half a metre beside a window): the cells grown
between them join their regions, their seeds stay apart, and each is found on its own
(recon.recesses)."""

from __future__ import annotations

import numpy as np
import pytest

from snapwright.model import Plane
from snapwright.recon.recesses import find_recesses

WALL = Plane(np.array([0.0, -1.0, 0.0]), 0.0)    # y = 0, facing -y; u = x, v = z
SIGMA = 0.107       # the accuracy acceptance's noise (0.005 D) on the tower
DENSITY = 260.0     # points per square metre on its walls
DEPTH = 0.264       # its openings' depth behind the wall
WINDOW = (1.4, 0.9, 2.66, 2.18)    # u0, v0, u1, v1 (tower seed 2's front wall)
DOOR = (3.22, 0.12, 4.32, 2.22)


@pytest.mark.parametrize("seed", range(4))
def test_a_door_beside_a_window_is_two_openings(seed):
    rng = np.random.default_rng(seed)
    count = rng.poisson(DENSITY * 7.0 * 5.0)
    true = np.column_stack([rng.uniform(0, 7, count), np.zeros(count), rng.uniform(0, 5, count)])
    for u0, v0, u1, v1 in (WINDOW, DOOR):
        inside = (true[:, 0] > u0) & (true[:, 0] < u1) & (true[:, 2] > v0) & (true[:, 2] < v1)
        true[inside, 1] = DEPTH
    found = find_recesses(WALL, true + rng.normal(0, SIGMA, true.shape), SIGMA)
    assert len(found) == 2 and all(r.depth > 0 for r in found)
    boxes = sorted((r.box.ravel() for r in found), key=lambda box: box[0])
    # each edge within a noise deviation of the truth's (a blurred step's edge is placed to a few cm)
    assert np.abs(np.array(boxes) - np.array([WINDOW, DOOR])).max() <= SIGMA
