"""A balcony door's sides (issue 4: on the balconies house the doors' left sides came out 0.06 to
0.08 m too far out and the doors' common width 0.11 m too wide)."""

from __future__ import annotations

import numpy as np
from door_scene import DOOR, SIGMA, WALL, door_scene
from test_recesses_alignment import STOREY, WALLS, _found, _nearest

from snapwright.recon.recesses import align_edges, find_recesses

PARAPET = (0.18, 0.3, 1.4, 1.0, 2.0)              # x0, x1 (its inner face), how far out, bottom, top


def _scene(seed: int) -> tuple[np.ndarray, tuple]:
    """The door with a parapet's two faces beside its left side, 0.7 m from it, one facing the
    left reveal's way and the other the other way (the wall between them hidden)."""
    px0, px1, out, bottom, top = PARAPET
    up, forth = np.array([0.0, 0.0, top - bottom]), np.array([0.0, -out, 0.0])
    return door_scene(seed, [(np.array([px1, 0.0, bottom]), up, forth, [1, 0, 0]),
                             (np.array([px0, 0.0, bottom]), up, forth, [-1, 0, 0])], (px0, px1, bottom, top))


def test_a_side_beside_a_parapet_is_placed_without_the_parapets_pull():
    # the parapet's inner face faces like the left reveal, 0.7 m (5 sigma) from it: beyond the
    # reach of the side's points, but its noise tail behind the wall reaches the reveal's window
    # (on the balconies house such points drew the doors' left sides 0.06 m out). The side knows
    # the parapet, where it meets the wall, and weighs the tail as a mixture with the reveal
    errors = []
    for seed in range(8):
        points, across = _scene(seed)
        (door,) = [r for r in find_recesses(WALL, points, SIGMA, across) if r.depth > 0]
        side = door.edges[0, 0]
        assert side.front is not None and abs(side.front - PARAPET[1]) < 0.05, side.front
        errors.append(door.box[0, 0] - DOOR[0])
    errors = np.array(errors)
    assert abs(errors.mean()) < 0.01 and np.abs(errors).max() < 0.06, errors


def test_doors_about_as_wide_as_the_windows_keep_their_own_width():
    # doors 1.1 x 2.1 m and windows 1.2 x 1.5 m: their widths differ by a few standard errors
    # only, their heights by many; one width for all makes a door 0.1 m too wide
    doors = [(16.0, 3.1, 17.1, 5.2)]
    walls = _found(0, [STOREY + doors] * len(WALLS))
    align_edges(walls, SIGMA)
    for wall in range(len(WALLS)):
        assert abs(np.ptp(_nearest(walls, wall, doors[0]).box[:, 0]) - 1.1) < 0.05
        assert abs(np.ptp(_nearest(walls, wall, STOREY[0]).box[:, 0]) - 1.2) < 0.03
