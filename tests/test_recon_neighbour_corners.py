"""Outline edges from the neighbouring planes (recon.neighbour_corners; issue 4: the dormer house).

Straightening at d_max cuts off edges not much longer than d_max (a dormer's valleys in the roof's
hole, a chimney's sides); where every stretch of an outline runs along another segment, the
neighbours' planes give the edges. Where the points put an edge elsewhere (an eave over its wall),
the straightened edge stays.
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy.spatial import cKDTree

from snapwright.evaluate.faces import truth_regions
from snapwright.geometry import closed_by_index
from snapwright.model import Plane
from snapwright.recon import reconstruct
from snapwright.recon.neighbour_corners import NeighbourLines
from snapwright.recon.pipeline import FEATURE_SPACINGS, PolygonizeSettings, segment_polygons
from snapwright.recon.straighten import StraightenSettings
from snapwright.synth import ScanSettings, make_building, simulate_scan

SPACING = 0.05
NOISE = 0.01
D_MAX = 0.3
REACH = 5 * SPACING


def _grid(rng, origin, first, second):
    """Noisy points at SPACING on the parallelogram origin + s first + t second (s, t in [0, 1])."""
    count = int(np.linalg.norm(np.cross(first, second)) / SPACING ** 2)
    s, t = rng.uniform(0, 1, (2, count))
    return origin + s[:, None] * first + t[:, None] * second + rng.normal(0, NOISE, (count, 3))


def _box(width: float, depth: float, overhang: float):
    """A width x depth box's top at 3 m on four sides, the back side (y = depth - overhang) set in
    under it: (points, labels, planes); segment 0 is the top."""
    rng = np.random.default_rng(3)
    back, up = depth - overhang, np.array([0, 0, 3.0])
    parts = [_grid(rng, up, np.array([width, 0, 0]), np.array([0, depth, 0])),
             _grid(rng, np.zeros(3), np.array([0, back, 0]), up),
             _grid(rng, np.array([width, 0, 0]), np.array([0, back, 0]), up),
             _grid(rng, np.zeros(3), np.array([width, 0, 0]), up),
             _grid(rng, np.array([0, back, 0]), np.array([width, 0, 0]), up)]
    planes = [Plane(np.array([0, 0, 1.0]), 3.0), Plane(np.array([-1.0, 0, 0]), 0.0),
              Plane(np.array([1.0, 0, 0]), width), Plane(np.array([0, -1.0, 0]), 0.0),
              Plane(np.array([0, 1.0, 0]), back)]
    return np.vstack(parts), np.repeat(np.arange(len(parts)), [len(p) for p in parts]), planes


def _top_outline(width: float, depth: float, overhang: float, d_max: float) -> np.ndarray:
    """The box top's exterior corners (k, 3) after straightening at ``d_max`` itself and the
    neighbours' refit. The pipeline bounds d_max per outline by a third of its width but not below
    FEATURE_SPACINGS spacings; the spacing is given so that the floor is ``d_max``: a cloud too
    sparse for the bound (or a hole, which it does not bound), where straightening cuts corners."""
    points, labels, planes = _box(width, depth, overhang)
    own = points[labels == 0]
    settings = PolygonizeSettings(StraightenSettings(d_max), 12, 3.0, d_max / FEATURE_SPACINGS)
    made, _, components, _ = segment_polygons(planes[0], own, 0, settings)
    lines = NeighbourLines(labels, planes, cKDTree(points), REACH, d_max)
    (polygon,) = [lines.refit(p, [shape for shape, _ in components], planes[0].to_2d(own)) for p in made]
    return planes[0].to_3d(polygon.exterior)


def test_a_face_about_d_max_wide_takes_its_neighbours_crossings_as_corners():
    """A 0.6 m chimney's top straightened at the dormer house's d_max (0.55 m): its sides are
    taken for rounded corners; the sides' planes give back all four."""
    corners = _top_outline(0.6, 0.6, 0.0, 0.55)
    truth = np.array([[0, 0, 3.0], [0.6, 0, 3], [0.6, 0.6, 3], [0, 0.6, 3]])
    assert len(corners) == 4
    # the sides' planes meet the top's exactly at the true corners: far closer than the noise
    gaps = np.linalg.norm(corners[:, None] - truth[None], axis=2).min(axis=0)
    assert gaps.max() < 1e-6


def test_an_eave_standing_out_over_its_wall_keeps_its_own_edge():
    """A 6 x 4 m flat roof, its back wall 0.15 m in under it (within reach of the eave's points,
    more than a third of d_max off the eave): the points' mass balance puts the edge at the eave,
    not on the wall."""
    corners = _top_outline(6.0, 4.0, 0.15, D_MAX)
    assert corners[:, 1].max() > 4.0 - 0.05
    assert np.all(np.abs(corners[:, 1] - (4.0 - 0.15)) > 0.1)


def _corners(ring: np.ndarray) -> int:
    """Corners of a 2D ring, collinear vertices left out."""
    return len(shapely.Polygon(ring).simplify(1e-3).exterior.coords) - 1


def test_the_dormer_house_closes_without_planes_of_its_own_caps_and_with_the_truths_polygons():
    """accept_snap's scan of the dormer house, seed 0. Straightened at d_max 0.55 m, the front
    roof's hole lost the dormer's two 1.1 m valleys (4 of its 6 corners): the snap closed what was
    left open by caps, planes of their own (21/18 polygons, max 0.023 of the diagonal). (Seed 1,
    in bench/accept_snap.py: the chimney's hole and top were triangles, 19/17, max 0.016.)"""
    truth = make_building("dormer", 0, details=False)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=0))
    result = reconstruct(scan)
    regions, _ = truth_regions(truth)
    true_holes = [(region.plane.to_3d(np.asarray(hole.coords)).mean(axis=0), _corners(np.asarray(hole.coords)))
                  for region in regions for hole in region.shape.interiors]
    soup_holes = [(polygon.plane.to_3d(hole).mean(axis=0), _corners(hole)) for polygon in result.soup
                  for hole in polygon.holes]
    assert soup_holes
    for centre, corners in soup_holes:   # each as many corners as the truth's hole it stands for
        nearest = min(true_holes, key=lambda hole: np.linalg.norm(hole[0] - centre))
        assert corners == nearest[1]
    assert result.snapping["watertight"] and closed_by_index(result.mesh)
    # a cap may fill a corner straightening cut off, as part of the polygon whose plane it lies in
    # (snap.close.join_coplanar_closures), never as a plane of its own
    assert not [name for name in result.mesh.objects if name.startswith("cap")]
    assert len(set(result.mesh.objects)) == len(regions)
