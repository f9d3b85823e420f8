"""Phase-1 polygon corners where the alpha shape loses them (thesis 5.4.3: corners at the crossings of edge lines).

A mono-pitch end wall seen by scanners: its eave corner under the roof's edge holds no points
(the outline cuts it with a chamfer) and its sloped side meets the ground at an acute corner
(the smooth regions round it). The polygon must still get the true corners.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from snapwright.model import Plane
from snapwright.recon.pipeline import PolygonizeSettings, segment_polygons
from snapwright.recon.straighten import StraightenSettings

# the wall in its own plane: ground edge, acute corner (35 degrees) at (10, 0), eave corner at (0, 4)
WALL = np.array([[0.0, 0.0], [10.0, 0.0], [10.0 - 4.0 / np.tan(np.radians(35.0)), 4.0], [0.0, 4.0]])
EAVE_CUT = 0.6          # legs of the unseen triangle at the eave corner (metres)
D_MAX = 0.5             # the pipeline's default for a house of about 16 m diagonal


def _scanned_wall(seed: int) -> tuple[Plane, np.ndarray]:
    """(plane, (N, 3) points) of the wall at 250 points per square metre, noise 2 cm in and off the plane."""
    rng = np.random.default_rng(seed)
    flat = rng.uniform([0, 0], [10, 4], (10_000, 2))
    flat = flat[shapely.contains_xy(shapely.Polygon(WALL), flat[:, 0], flat[:, 1])]
    under_eave = flat[:, 0] + (4.0 - flat[:, 1]) < EAVE_CUT
    flat = flat[~under_eave] + rng.normal(0, 0.02, (np.sum(~under_eave), 2))
    plane = Plane(np.array([0.0, -1.0, 0.0]), 3.0)      # a vertical wall facing -y
    points = plane.to_3d(flat) + rng.normal(0, 0.02, (len(flat), 1)) * plane.normal
    return plane, points


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cut_eave_and_acute_corners_come_back(seed):
    plane, points = _scanned_wall(seed)
    settings = PolygonizeSettings(StraightenSettings(D_MAX), min_points=24, alpha_factor=3.0)
    polygons, _, components, _ = segment_polygons(plane, points, 0, settings)
    assert len(polygons) == 1
    corners = plane.to_2d(polygons[0].exterior_3d())
    # the data really lost the eave corner: the alpha outline passes well inside it
    assert components[0][0].exterior.distance(shapely.Point(0.0, 4.0)) > 0.3
    diagonal = np.linalg.norm(WALL.max(axis=0) - WALL.min(axis=0))
    gaps = np.linalg.norm(WALL[:, None] - corners[None], axis=2).min(axis=1)
    assert gaps.max() < 0.01 * diagonal, (gaps, corners)
    assert len(corners) == len(WALL)      # no chamfer edge left at the eave
