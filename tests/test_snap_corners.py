"""Corners phase 1 straightened away are given back to the snap (snap.corners)."""

from __future__ import annotations

import numpy as np
from shapely.geometry.polygon import orient

from snapwright.evaluate.faces import truth_regions
from snapwright.model import PlanarPolygon, Plane
from snapwright.snap import SnapSettings, snap_polygons
from snapwright.snap.corners import with_corners
from snapwright.synth import make_building


def dormer_soup_without_gable_corners(seed: int = 4):
    """The dormer house's faces on their true planes, the dormer's two roofs with one straight
    edge from the valley to the ridge (the corners at the rear gable's base left out, as phase 1
    does when the gable is short); also the gable's index and its base corners."""
    truth = make_building("dormer", seed, details=False)
    regions, _ = truth_regions(truth)
    gable = min(range(len(regions)), key=lambda r: regions[r].shape.area)
    corners = regions[gable].corners_3d()
    base = corners[corners[:, 2] < corners[:, 2].max() - 1e-6]
    polygons = []
    for segment, region in enumerate(regions):
        shape = orient(region.shape, 1.0)
        exterior = np.asarray(shape.exterior.coords)[:-1]
        if abs(region.plane.normal[0]) > 0.5 and region.plane.normal[2] > 0.5:   # the dormer's roofs
            at_base = np.linalg.norm(region.plane.to_3d(exterior)[:, None] - base[None], axis=2).min(axis=1) < 1e-6
            exterior = exterior[~at_base]
        polygons.append(PlanarPolygon(region.plane, exterior, [np.asarray(h.coords)[:-1] for h in shape.interiors],
                                      segment))
    return truth, polygons, gable, base


def test_a_straight_edge_past_a_short_gable_gets_its_corners_back_and_the_gable_keeps_its_plane():
    truth, polygons, gable, base = dormer_soup_without_gable_corners()
    true_normal = polygons[gable].plane.normal
    diagonal = truth.diagonal
    result = snap_polygons(polygons, SnapSettings(0.04 * diagonal, diagonal / 30))
    # without the corners the snap leaves the dormer's back open (or turns the gable into the roof)
    assert result.report["watertight"] and result.report["corners_given_back"] == 2
    normal = result.soup.normals()[gable]
    assert np.degrees(np.arccos(min(1.0, abs(float(normal @ true_normal))))) < 0.2
    # both base corners are corners of the welded model again, where the three planes meet
    nearest = np.linalg.norm(result.mesh.vertices[None] - base[:, None], axis=2).min(axis=1)
    assert nearest.max() < 1e-3 * diagonal, nearest


def test_a_soup_without_lost_corners_gets_none():
    truth = make_building("dormer", 4, details=False)
    regions, _ = truth_regions(truth)
    polygons = [PlanarPolygon(r.plane, np.asarray(orient(r.shape, 1.0).exterior.coords)[:-1],
                              [np.asarray(h.coords)[:-1] for h in orient(r.shape, 1.0).interiors], k)
                for k, r in enumerate(regions)]
    result = snap_polygons(polygons, SnapSettings(0.04 * truth.diagonal, truth.diagonal / 30))
    assert result.report["watertight"] and result.report["corners_given_back"] == 0


def test_a_corner_that_would_fold_the_ring_is_put_on_the_edge():
    plane = Plane(np.array([0.0, 0.0, 1.0]), 0.0)
    corners = np.array([(0, 0, 0), (2, 0, 0), (2, 2, 0), (0, 2, 0.0)])   # counter-clockwise: u is x, v is y
    square = PlanarPolygon(plane, plane.to_2d(corners), [], 0)
    edge = 0   # from (0, 0, 0) to the next corner along x
    (inside,), count = with_corners([square], [(edge, np.array([1.0, -0.3, 0.5]))])
    assert count == 1
    np.testing.assert_allclose(square.plane.to_3d(inside.exterior)[1], [1.0, -0.3, 0.0])
    # a point beyond the opposite edge would make the ring cross itself: it goes onto the edge
    (folded,), _ = with_corners([square], [(edge, np.array([1.0, 2.5, 0.0]))])
    np.testing.assert_allclose(square.plane.to_3d(folded.exterior)[1], [1.0, 0.0, 0.0])
    assert len(folded.exterior) == 5 and folded.shape.is_valid
