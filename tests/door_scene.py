"""A door recessed in a front wall with a surface running on in front of the wall beside it (a
balcony's slab under the sill, a parapet beside a side): the scene of the balcony-door tests of
recon.recesses (test_recesses_sills, test_recesses_sides)."""

from __future__ import annotations

import numpy as np

from snapwright.model import Plane

SIGMA = 0.136          # metres: the accept_snap noise (0.005 D) on the balconies house
DENSITY = 330.0        # points per square metre, as its walls are scanned
DEPTH = 0.1            # the door's depth behind the wall
WALL = Plane(np.array([0.0, -1.0, 0.0]), 0.0)     # the front wall y = 0 (facing the street, -y); u = x, v = z
DOOR = (1.0, 1.1, 2.0, 3.2)                       # x0, z0 (the sill), x1, z1


def patch(rng, corner: np.ndarray, span_a: np.ndarray, span_b: np.ndarray) -> np.ndarray:
    """Points on the parallelogram ``corner`` + [0, 1] ``span_a`` + [0, 1] ``span_b``, evenly."""
    count = rng.poisson(DENSITY * np.linalg.norm(np.cross(span_a, span_b)))
    a, b = rng.uniform(0, 1, (2, count, 1))
    return corner + a * span_a + b * span_b


def door_scene(seed: int, surfaces, hidden: tuple[float, float, float, float]) -> tuple[np.ndarray, tuple]:
    """Noisy points of the wall and the door's pane, and of the surfaces across the wall with
    their normals: the door's four reveals and ``surfaces`` ((corner, span_a, span_b, normal)
    each); the wall in ``hidden`` (x0, x1, z0, z1), behind those surfaces, is not scanned."""
    rng = np.random.default_rng(seed)
    x0, z0, x1, z1 = DOOR
    wall = patch(rng, np.array([0.0, 0.0, 0.0]), np.array([3.0, 0.0, 0.0]), np.array([0.0, 0.0, 4.0]))
    in_door = (wall[:, 0] > x0) & (wall[:, 0] < x1) & (wall[:, 2] > z0) & (wall[:, 2] < z1)
    wall[in_door, 1] = DEPTH
    hx0, hx1, hz0, hz1 = hidden
    covered = (wall[:, 0] > hx0) & (wall[:, 0] < hx1) & (wall[:, 2] > hz0) & (wall[:, 2] < hz1)
    behind = np.array([0.0, DEPTH, 0.0])
    reveals = [(np.array([x0, 0.0, z0]), np.array([x1 - x0, 0.0, 0.0]), behind, [0, 0, 1]),
               (np.array([x0, 0.0, z1]), np.array([x1 - x0, 0.0, 0.0]), behind, [0, 0, -1]),
               (np.array([x0, 0.0, z0]), np.array([0.0, 0.0, z1 - z0]), behind, [1, 0, 0]),
               (np.array([x1, 0.0, z0]), np.array([0.0, 0.0, z1 - z0]), behind, [-1, 0, 0])]
    across = [(patch(rng, np.asarray(c, float), np.asarray(a, float), np.asarray(b, float)), n)
              for c, a, b, n in reveals + list(surfaces)]
    points = np.concatenate([p for p, _ in across])
    normals = np.concatenate([np.tile(n, (len(p), 1)) for p, n in across]).astype(float)
    noisy = lambda p: p + rng.normal(0, SIGMA, p.shape)    # noqa: E731
    return noisy(wall[~covered]), (noisy(points), normals)
