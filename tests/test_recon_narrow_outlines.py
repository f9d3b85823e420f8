"""Outlines of faces only a few d_max wide (a chimney's sides; issue 4: the dormer house, seeds 2
and 3): the pipeline straightens them at a feature size bounded by their width, and judges
whether straightening strayed from the neighbours' lines (recon.neighbour_corners) at that same
size, not at the cloud's.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from snapwright.evaluate.faces import truth_regions
from snapwright.geometry import closed_by_index
from snapwright.model import Plane
from snapwright.recon import reconstruct
from snapwright.recon.neighbour_corners import EDGE_TOLERANCE, NeighbourLines
from snapwright.recon.pipeline import FEATURE_SPACINGS, PolygonizeSettings, segment_polygons
from snapwright.recon.straighten import StraightenSettings
from snapwright.synth import ScanSettings, make_building, simulate_scan

SPACING = 0.05
NOISE = 0.03
CLOUD_D_MAX = 0.55        # the dormer house's d_max (0.03 of its diagonal)
WIDTH, LENGTH, HEIGHT = 0.6, 2.4, 2.0


def _grid(rng, origin, first, second):
    """Noisy points at SPACING on the parallelogram origin + s first + t second (s, t in [0, 1])."""
    count = int(np.linalg.norm(np.cross(first, second)) / SPACING ** 2)
    s, t = rng.uniform(0, 1, (2, count))
    return origin + s[:, None] * first + t[:, None] * second + rng.normal(0, NOISE, (count, 3))


def _narrow_top(seed: int) -> np.ndarray:
    """The outline corners (k, 3) phase 1 gives the 0.6 x 2.4 m top of a block whose four sides
    were scanned too, straightened as the pipeline does (d_max bounded by the width) and refit
    from the sides' planes."""
    rng = np.random.default_rng(seed)
    up, across, along = np.array([0, 0, HEIGHT]), np.array([WIDTH, 0, 0]), np.array([0, LENGTH, 0])
    parts = [_grid(rng, up, across, along), _grid(rng, np.zeros(3), along, up), _grid(rng, across, along, up),
             _grid(rng, np.zeros(3), across, up), _grid(rng, along, across, up)]
    planes = [Plane(np.array([0, 0, 1.0]), HEIGHT), Plane(np.array([-1.0, 0, 0]), 0.0),
              Plane(np.array([1.0, 0, 0]), WIDTH), Plane(np.array([0, -1.0, 0]), 0.0),
              Plane(np.array([0, 1.0, 0]), LENGTH)]
    points = np.vstack(parts)
    labels = np.repeat(np.arange(len(parts)), [len(p) for p in parts])
    settings = PolygonizeSettings(StraightenSettings(CLOUD_D_MAX), 12, 3.0, SPACING)
    lines = NeighbourLines(labels, planes, cKDTree(points), 5 * SPACING, CLOUD_D_MAX)
    (polygon,) = segment_polygons(planes[0], points[labels == 0], 0, settings, lines)[0]
    return planes[0].to_3d(polygon.exterior)


@pytest.mark.parametrize("seed", range(6))
def test_a_narrow_face_keeps_no_corner_cut_by_more_than_its_own_straightening_allows(seed):
    """Straightened at its own d_max (a third of its 0.6 m width), the top may stray from the
    sides' lines by a third of that; judged at the cloud's d_max (0.55 m) it kept cut corners
    and extra vertices up to 0.15 m off (seeds 0, 3, 4, 5), which the snap then pulled onto the
    wrong planes (a sliver left open at the dormer house's chimney)."""
    own_d_max = max(WIDTH / 3, FEATURE_SPACINGS * SPACING)
    corners = _narrow_top(seed)
    truth = np.array([[0, 0, HEIGHT], [WIDTH, 0, HEIGHT], [WIDTH, LENGTH, HEIGHT], [0, LENGTH, HEIGHT]])
    assert len(corners) == 4
    gaps = np.linalg.norm(corners[:, None] - truth[None], axis=2).min(axis=0)
    assert gaps.max() < own_d_max * EDGE_TOLERANCE


def test_the_dormer_house_seed_3_closes_with_the_truths_polygons_and_no_cap():
    """accept_snap's scan of the dormer house, seed 3: the chimney's side kept a corner cut off,
    a cap closed the sliver left at it (18/17 polygons, max 0.0016 of the diagonal, 3 x the
    data's floor)."""
    truth = make_building("dormer", 3, details=False)
    result = reconstruct(simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=3)))
    assert result.snapping["watertight"] and closed_by_index(result.mesh)
    assert not [name for name in result.mesh.objects if name.startswith("cap")]
    assert len(set(result.mesh.objects)) == len(truth_regions(truth)[0])
