"""Phase-1 outlines where an occlusion hole cuts into a face at its edge (issue 3 with holes).

The hole's rim is a circular dip of the outline; the simplification makes chords of it that end in
reflex corners, and their lines met the straight edge beside them beyond the face (up to d_max
out, at an acute angle). A notch whose rim lies on a circle and whose bridge carries on the edge
beside it is bridged (straighten.bridged_notches); a recess with straight sides stays, and so does
the notch of a hole that took a corner of the face.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from snapwright.model import Plane
from snapwright.recon.pipeline import PolygonizeSettings, segment_polygons
from snapwright.recon.straighten import StraightenSettings

D_MAX = 0.5
NOISE = 0.02


def _outline(flat: np.ndarray, seed: int) -> np.ndarray:
    """The phase-1 exterior (k, 2) of one segment's 2D points ``flat`` (N, 2), noise added."""
    rng = np.random.default_rng(seed)
    plane = Plane(np.array([0.0, -1.0, 0.0]), 3.0)
    points = plane.to_3d(flat + rng.normal(0, NOISE, flat.shape))
    settings = PolygonizeSettings(StraightenSettings(D_MAX), min_points=24, alpha_factor=3.0)
    polygons, _, _, _ = segment_polygons(plane, points, 0, settings)
    assert len(polygons) == 1
    return plane.to_2d(polygons[0].exterior_3d())


def _wall(seed: int, width: float = 11.0, height: float = 3.0) -> np.ndarray:
    """(N, 2) points of a width x height wall at 250 points per square metre."""
    rng = np.random.default_rng(seed)
    return rng.uniform([0.0, 0.0], [width, height], (int(250 * width * height), 2))


def _corner_errors(corners: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Each true corner's distance to the nearest outline corner."""
    return np.linalg.norm(truth[:, None] - corners[None], axis=2).min(axis=1)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("centre, radius", [((-0.2, 1.3), 0.9), ((11.3, 1.5), 0.7), ((4.0, 3.3), 0.9)])
def test_a_hole_cutting_into_an_edge_is_bridged(seed, centre, radius):
    flat = _wall(seed)
    flat = flat[np.linalg.norm(flat - centre, axis=1) > radius]     # an occluder's shadow
    corners = _outline(flat, seed)
    truth = np.array([[0.0, 0.0], [11.0, 0.0], [11.0, 3.0], [0.0, 3.0]])
    assert len(corners) == 4, corners
    assert _corner_errors(corners, truth).max() <= D_MAX / 3, corners
    outside = shapely.distance(shapely.Polygon(truth), shapely.points(corners))
    assert outside.max() <= D_MAX / 3, corners


@pytest.mark.parametrize("seed", [0, 1])
def test_a_recess_with_straight_sides_keeps_its_corners(seed):
    # a dormer-sized rectangular recess into the top edge: a real notch, not a hole's rim
    flat = _wall(seed)
    flat = flat[~((flat[:, 0] > 4.0) & (flat[:, 0] < 6.0) & (flat[:, 1] > 1.8))]
    corners = _outline(flat, seed)
    truth = np.array([[0.0, 0.0], [11.0, 0.0], [11.0, 3.0], [6.0, 3.0], [6.0, 1.8], [4.0, 1.8], [4.0, 3.0],
                      [0.0, 3.0]])
    assert len(corners) == len(truth), corners
    assert _corner_errors(corners, truth).max() <= D_MAX / 3, corners


@pytest.mark.parametrize("seed, centre, radius", [(0, (11.0, 0.0), 1.2), (1, (11.0, 0.0), 1.2),
                                                  (1, (0.0, 3.0), 1.0), (1, (0.0, 0.0), 1.0)])
def test_a_hole_that_took_a_corner_keeps_its_notch(seed, centre, radius):
    # the edges beside the notch meet beyond its bridge, at the lost corner: a bridge there would
    # be a chord cutting the face's corner off, which no neighbour face's edge follows
    flat = _wall(seed)
    flat = flat[np.linalg.norm(flat - centre, axis=1) > radius]
    corners = _outline(flat, seed)
    on_rim = np.abs(np.linalg.norm(corners - centre, axis=1) - radius)
    assert on_rim.min() <= D_MAX / 3, corners
    visible = shapely.box(0.0, 0.0, 11.0, 3.0).difference(shapely.Point(centre).buffer(radius))
    assert shapely.distance(visible, shapely.points(corners)).max() <= D_MAX / 3, corners
