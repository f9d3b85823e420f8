"""A balcony door's sides (issue 4: on the balconies house the doors' left sides came out 0.06 to
0.08 m too far out and the doors' common width 0.11 m too wide)."""

from __future__ import annotations

import numpy as np
from test_recesses_alignment import SIGMA, STOREY, WALLS, _found, _nearest

from snapwright.model import Plane
from snapwright.recon.recesses import align_edges, find_recesses

DENSITY = 330.0        # points per square metre, as the balconies house's walls are scanned
DEPTH = 0.1            # the door's depth behind the wall
WALL = Plane(np.array([0.0, -1.0, 0.0]), 0.0)     # the front wall y = 0; u = x, v = z
DOOR = (1.0, 1.1, 2.0, 3.2)                       # x0, z0, x1, z1
PARAPET = (0.18, 0.3, 1.4, 1.0, 2.0)              # x0, x1 (its inner face), how far out, bottom, top


def _patch(rng, corner: np.ndarray, span_a: np.ndarray, span_b: np.ndarray) -> np.ndarray:
    """Points on the parallelogram ``corner`` + [0, 1] ``span_a`` + [0, 1] ``span_b``, evenly."""
    count = rng.poisson(DENSITY * np.linalg.norm(np.cross(span_a, span_b)))
    a, b = rng.uniform(0, 1, (2, count, 1))
    return corner + a * span_a + b * span_b


def _scene(seed: int) -> tuple[np.ndarray, tuple]:
    """Noisy points of the wall and the door's pane and of the surfaces across it with their
    normals: the door's four reveals and a parapet's two faces beside the door's left side,
    0.7 m from it, facing the left reveal's way and the other (the wall between them hidden)."""
    rng = np.random.default_rng(seed)
    x0, z0, x1, z1 = DOOR
    px0, px1, out, bottom, top = PARAPET
    wall = _patch(rng, np.array([0.0, 0.0, 0.0]), np.array([3.0, 0.0, 0.0]), np.array([0.0, 0.0, 4.0]))
    in_door = (wall[:, 0] > x0) & (wall[:, 0] < x1) & (wall[:, 2] > z0) & (wall[:, 2] < z1)
    wall[in_door, 1] = DEPTH
    hidden = (wall[:, 0] > px0) & (wall[:, 0] < px1) & (wall[:, 2] > bottom) & (wall[:, 2] < top)
    behind, up, forth = np.array([0.0, DEPTH, 0.0]), np.array([0.0, 0.0, top - bottom]), np.array([0.0, -out, 0.0])
    across = [(_patch(rng, np.array([x0, 0.0, z0]), np.array([x1 - x0, 0.0, 0.0]), behind), [0, 0, 1]),
              (_patch(rng, np.array([x0, 0.0, z1]), np.array([x1 - x0, 0.0, 0.0]), behind), [0, 0, -1]),
              (_patch(rng, np.array([x0, 0.0, z0]), np.array([0.0, 0.0, z1 - z0]), behind), [1, 0, 0]),
              (_patch(rng, np.array([x1, 0.0, z0]), np.array([0.0, 0.0, z1 - z0]), behind), [-1, 0, 0]),
              (_patch(rng, np.array([px1, 0.0, bottom]), up, forth), [1, 0, 0]),
              (_patch(rng, np.array([px0, 0.0, bottom]), up, forth), [-1, 0, 0])]
    points = np.concatenate([p for p, _ in across])
    normals = np.concatenate([np.tile(n, (len(p), 1)) for p, n in across]).astype(float)
    noisy = lambda p: p + rng.normal(0, SIGMA, p.shape)    # noqa: E731
    return noisy(wall[~hidden]), (noisy(points), normals)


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
