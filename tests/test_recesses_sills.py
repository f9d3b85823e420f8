"""A balcony door's sill over its slab (issue 4: on the balconies house the sills came out 0.05 to
0.09 m low, the slab's top 0.1 m below them within the noise)."""

from __future__ import annotations

import numpy as np

from snapwright.model import Plane
from snapwright.recon.recesses import find_recesses, reveal_share

SIGMA = 0.136          # metres: the accept_snap noise (0.005 D) on the balconies house
DENSITY = 330.0        # points per square metre, as its walls are scanned
DEPTH = 0.1            # the door's depth behind the wall
WALL = Plane(np.array([0.0, -1.0, 0.0]), 0.0)     # the front wall y = 0; u = x, v = z
DOOR = (1.0, 1.1, 2.0, 3.2)                       # x0, z0 (the sill), x1, z1
SLAB = (0.4, 2.6, 1.4, 0.8, 1.0)                  # x0, x1, how far out, bottom, top: 0.1 m under the sill


def _patch(rng, corner: np.ndarray, span_a: np.ndarray, span_b: np.ndarray) -> np.ndarray:
    """Points on the parallelogram ``corner`` + [0, 1] ``span_a`` + [0, 1] ``span_b``, evenly."""
    count = rng.poisson(DENSITY * np.linalg.norm(np.cross(span_a, span_b)))
    a, b = rng.uniform(0, 1, (2, count, 1))
    return corner + a * span_a + b * span_b


def _scene(seed: int) -> tuple[np.ndarray, tuple]:
    """Noisy points of the wall and the door's pane (facing the street, -y) and of the surfaces
    across it with their normals: the door's four reveals and the slab's top and underside
    running on in front (the wall behind the slab is hidden)."""
    rng = np.random.default_rng(seed)
    x0, z0, x1, z1 = DOOR
    sx0, sx1, out, bottom, top = SLAB
    wall = _patch(rng, np.array([0.0, 0.0, 0.0]), np.array([3.0, 0.0, 0.0]), np.array([0.0, 0.0, 4.0]))
    in_door = (wall[:, 0] > x0) & (wall[:, 0] < x1) & (wall[:, 2] > z0) & (wall[:, 2] < z1)
    wall[in_door, 1] = DEPTH
    under_slab = (wall[:, 0] > sx0) & (wall[:, 0] < sx1) & (wall[:, 2] > bottom) & (wall[:, 2] < top)
    behind = np.array([0.0, DEPTH, 0.0])
    across = [(_patch(rng, np.array([x0, 0.0, z0]), np.array([x1 - x0, 0.0, 0.0]), behind), [0, 0, 1]),
              (_patch(rng, np.array([x0, 0.0, z1]), np.array([x1 - x0, 0.0, 0.0]), behind), [0, 0, -1]),
              (_patch(rng, np.array([x0, 0.0, z0]), np.array([0.0, 0.0, z1 - z0]), behind), [1, 0, 0]),
              (_patch(rng, np.array([x1, 0.0, z0]), np.array([0.0, 0.0, z1 - z0]), behind), [-1, 0, 0]),
              (_patch(rng, np.array([sx0, -out, top]), np.array([sx1 - sx0, 0.0, 0.0]), np.array([0.0, out, 0.0])),
               [0, 0, 1]),
              (_patch(rng, np.array([sx0, -out, bottom]), np.array([sx1 - sx0, 0.0, 0.0]), np.array([0.0, out, 0.0])),
               [0, 0, -1])]
    points = np.concatenate([p for p, _ in across])
    normals = np.concatenate([np.tile(n, (len(p), 1)) for p, n in across]).astype(float)
    noisy = lambda p: p + rng.normal(0, SIGMA, p.shape)    # noqa: E731
    return noisy(wall[~under_slab]), (noisy(points), normals)


def test_a_sill_over_a_slab_is_placed_without_the_slabs_pull():
    # the slab's noise tail behind the wall is about half as many points as the sill's reveal and
    # 0.1 m lower, and the wall the slab hides leaves fewer wall points below the sill than pane
    # points above it: taken as the reveal's and a full wall, they put the sill some 0.05 m low
    # on average; modeled, a sill is off by about 0.04 m either way, so the mean of eight is
    # within 0.025 m and none beyond 0.1 m
    errors = []
    for seed in range(8):
        points, across = _scene(seed)
        (door,) = [r for r in find_recesses(WALL, points, SIGMA, across) if r.depth > 0]
        errors.append(door.box[0, 1] - DOOR[1])
    errors = np.array(errors)
    assert abs(errors.mean()) < 0.025 and np.abs(errors).max() < 0.1, errors


def test_the_reveal_share_is_the_share_of_reveal_points_at_each_height():
    # a reveal DEPTH deep and a slab 1.4 m deep scanned alike per area, both blurred by the noise:
    # at each height off the wall, the share of the points that are the reveal's
    rng = np.random.default_rng(0)
    reveal = -rng.uniform(0, DEPTH, 100_000)
    slab = rng.uniform(0, 1.4, 1_400_000)
    height = np.concatenate([reveal, slab]) + rng.normal(0, SIGMA, 1_500_000)
    is_reveal = np.arange(len(height)) < len(reveal)
    for low in np.arange(-0.4, 0.4, 0.05):
        inside = (height >= low) & (height < low + 0.05)
        assert abs(is_reveal[inside].mean() - reveal_share(np.array([low + 0.025]), DEPTH, SIGMA)[0]) < 0.03, low
    # the slab's tail outnumbers the reveal's points half its depth behind the wall (sigma > DEPTH)
    assert reveal_share(np.array([-DEPTH / 2]), DEPTH, SIGMA)[0] < 0.5
