"""Walls of the 2.5D closure stay planar (snap.roofprisms): outline pieces are joined into one wall
only where the whole run is straight, not just each piece against the last one.

A flat roof's outline turns by 2.9 degrees across a 1 mm piece: each of the three pieces continues
its neighbour within the weld distance, yet one wall over all three would bend 0.12 m out of its
plane, and a project (which keeps every polygon planar) opens there (city3d building_30).
"""

from __future__ import annotations

import numpy as np

from snapwright.geometry import closed_by_index, newell_normal
from snapwright.model import PlanarPolygon, Plane
from snapwright.snap.roofprisms import WELD, roof_prisms

TOLERANCE = 1.0
HEIGHT = 4.0
# the front edge: (0, 0) -> (5, 0), a 1 mm piece, then on to (10, 0.25)
OUTLINE = np.array([[0.0, 0.0], [5.0, 0.0], [5.001, 0.00004], [10.0, 0.25], [10.0, 5.0], [0.0, 5.0]])


def test_a_bend_through_a_tiny_piece_is_two_planar_walls():
    # the premise: every piece continues the last within the weld distance
    eps = WELD * TOLERANCE
    for a, b, c in (OUTLINE[:3], OUTLINE[1:4]):
        (x1, y1), (x2, y2) = c - a, b - a
        assert abs(x1 * y2 - y1 * x2) / np.linalg.norm(c - a) <= eps
    ring = np.column_stack([OUTLINE, np.full(len(OUTLINE), HEIGHT)])
    plane = Plane(np.array([0.0, 0.0, 1.0]), HEIGHT)
    prisms = roof_prisms([PlanarPolygon(plane, plane.to_2d(ring), segment=0)], 0.0, TOLERANCE)
    mesh = prisms.mesh
    assert closed_by_index(mesh)
    bends = [np.abs((mesh.vertices[f] - mesh.vertices[f].mean(axis=0)) @ newell_normal(mesh.vertices[f])).max()
             for f in mesh.faces]
    assert max(bends) <= eps, bends   # within the weld distance, as the project welds
    # the straight stretch (0, 0) -> (5, 0) -> (5.001, 0.00004) is still one wall
    fronts = [f for f, group in zip(mesh.faces, mesh.groups) if group == "wall"
              and np.all(mesh.vertices[f][:, 1] < 0.3) and np.ptp(mesh.vertices[f][:, 0]) > 1]
    assert len(fronts) == 2, [mesh.vertices[f][:, :2].round(4).tolist() for f in fronts]
