"""Small polygons among a building's feature size keep their corners (thesis 5.4.2-5.4.3).

d_max, the smallest feature kept, defaults to 3% of the building's diagonal: about 0.55 m on an
18 m house. A chimney's top (a 0.6 m square) or side (a 0.6 m strip up its height) has edges of
about d_max, which the corner detection cannot tell from rounded corners unless the ring's own
size bounds its feature size. Each polygon must keep its four corners within 1% of the house's
diagonal, with no vertex added.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from snapwright.model import Plane
from snapwright.recon.pipeline import PolygonizeSettings, segment_polygons
from snapwright.recon.straighten import StraightenSettings

HOUSE_DIAGONAL = 18.0
D_MAX = 0.03 * HOUSE_DIAGONAL          # the pipeline's default for the house
DENSITY = 400.0                        # points per square metre (spacing about 5 cm)
NOISE = 0.03                           # metres, in and off the plane


def _scanned(rectangle: np.ndarray, seed: int) -> tuple[Plane, np.ndarray]:
    """(plane, (N, 3) points) of a sampled, noisy rectangle on a vertical plane facing -y."""
    rng = np.random.default_rng(seed)
    low, high = rectangle.min(axis=0), rectangle.max(axis=0)
    count = int(DENSITY * np.prod(high - low))
    flat = rng.uniform(low, high, (count, 2)) + rng.normal(0, NOISE, (count, 2))
    plane = Plane(np.array([0.0, -1.0, 0.0]), 3.0)
    return plane, plane.to_3d(flat) + rng.normal(0, NOISE, (count, 1)) * plane.normal


def _box(width: float, height: float) -> np.ndarray:
    return np.array([[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]])


@pytest.mark.parametrize("shape", [_box(0.6, 0.6), _box(0.6, 3.0)], ids=["chimney top", "chimney side"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_small_ring_keeps_its_corners(shape, seed):
    plane, points = _scanned(shape, seed)
    settings = PolygonizeSettings(StraightenSettings(D_MAX), min_points=24, alpha_factor=3.0,
                                  spacing=0.5 / np.sqrt(DENSITY))
    polygons, _, components, _ = segment_polygons(plane, points, 0, settings)
    assert len(components) == 1 and len(polygons) == 1
    corners = plane.to_2d(polygons[0].exterior_3d())
    gaps = np.linalg.norm(shape[:, None] - corners[None], axis=2).min(axis=1)
    assert gaps.max() <= 0.01 * HOUSE_DIAGONAL, (gaps, corners)
    assert len(corners) == len(shape), corners
    # the polygon covers the rectangle, not a triangle or sliver inside it
    truth = shapely.Polygon(shape)
    assert shapely.Polygon(corners).intersection(truth).area >= 0.8 * truth.area
