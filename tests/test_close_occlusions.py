"""Closing across occlusions (issue 4, holes and outliers): holes whose rim meets no polygon filled,
corners folded past a neighbour's plane cut back, closing faces in a polygon's plane made part of
it; and the bench's measure of the scan's gaps at the truth's creases."""

from __future__ import annotations

import numpy as np
import pytest

from snapwright.evaluate import evaluate_against_reference
from snapwright.evaluate.faces import truth_regions
from snapwright.evaluate.gaps import crease_gaps
from snapwright.geometry import closed_by_index
from snapwright.io import PolygonMesh
from snapwright.recon import reconstruct
from snapwright.snap.close import cap_planar_loops, cut_folded_spikes, join_coplanar_closures
from snapwright.synth import ScanSettings, make_building, simulate_scan

# the unit cube's corners, x fastest, then y, then z
CUBE = np.array([(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=np.float64)


def spiked_cube() -> PolygonMesh:
    """A unit cube whose -y side juts out past the +x side's plane at (1.3, 0, 0.6), between the
    corners (1, 0, 0.4) and (1, 0, 0.8) that both sides share: phase 1's straightened outline of a
    notch an occlusion cut at the crease, as snapping leaves it."""
    v = np.vstack([CUBE, [(1, 0, 0.4), (1.3, 0, 0.6), (1, 0, 0.8)]])
    faces = [[0, 1, 8, 9, 10, 5, 4],      # -y, with the spike 9
             [1, 3, 7, 5, 10, 8],         # +x, through the shared corners 8 and 10
             [3, 2, 6, 7], [2, 0, 4, 6], [0, 2, 3, 1], [4, 5, 7, 6]]
    return PolygonMesh(v, faces, objects=[f"polygon_{k}" for k in range(6)])


def test_a_corner_folded_past_a_neighbours_plane_is_cut_back_to_the_crease():
    mesh = spiked_cube()
    assert not closed_by_index(mesh)
    cut, count = cut_folded_spikes(mesh, 1e-6)
    assert count == 1 and closed_by_index(cut)
    assert 9 not in cut.faces[0] and cut.vertices[cut.faces[0], 0].max() == pytest.approx(1.0)
    # capped instead, the spike's open triangle would close it by doubling the side's own corner
    _, caps, _, _ = cap_planar_loops(mesh, 1e-6)
    assert caps == 1


def test_a_gable_whose_roof_is_missing_keeps_its_apex():
    # a house with gable ends at y = 0 and y = 1 and no roof: the open loop runs over each gable's
    # apex along two edges of one face, an ear of it, but the apex lies beyond no neighbour's plane
    v = np.vstack([CUBE, [(0.5, 0, 1.5), (0.5, 1, 1.5)]])
    faces = [[0, 1, 5, 8, 4], [3, 2, 6, 9, 7], [1, 3, 7, 5], [2, 0, 4, 6], [0, 2, 3, 1]]
    mesh = PolygonMesh(v, faces, objects=[f"polygon_{k}" for k in range(5)])
    kept, count = cut_folded_spikes(mesh, 1e-6)
    assert count == 0 and [f.tolist() for f in kept.faces] == faces


def test_closing_faces_in_a_bordering_polygons_plane_join_it_and_no_others():
    # the -y side of a unit cube in two: a polygon and a cap that closed an occluded notch of it;
    # an extruded wall on the +x side (no polygon there in its plane) and the ground stay themselves
    v = np.vstack([CUBE, [(0.5, 0, 0), (0.5, 0, 1)]])
    faces = [[0, 8, 9, 4], [8, 1, 5, 9], [1, 3, 7, 5], [3, 2, 6, 7], [2, 0, 4, 6], [0, 2, 3, 1], [4, 5, 7, 6]]
    objects = ["polygon_0", "cap_0", "wall_0", "polygon_1", "polygon_2", "ground", "polygon_3"]
    groups = ["wall", "cap", "wall", "wall", "wall", "ground", "roof"]
    joined, count = join_coplanar_closures(PolygonMesh(v, faces, groups, objects), 1e-6)
    assert count == 1
    assert joined.objects == ["polygon_0", "polygon_0", "wall_0", "polygon_1", "polygon_2", "ground", "polygon_3"]
    assert joined.groups[1] == "wall"


def holed_scan(kind: str, seed: int):
    truth = make_building(kind, seed, details=False)
    return truth, simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=seed, holes=3, outliers=0.01))


@pytest.mark.parametrize("kind, seed", [
    ("tower", 1),      # a corner of a wall folded past its neighbour at an occluded crease
    ("setback", 1),    # an occlusion's hole in the lower roof, one corner near the upper block's
    ("gable", 0),      # a cap across an occluded notch, in its wall's plane
])
def test_occluded_scans_close_with_the_truths_polygons(kind, seed):
    truth, scan = holed_scan(kind, seed)
    result = reconstruct(scan)
    assert result.snapping["watertight"]
    assert len(set(result.mesh.objects)) == len(truth_regions(truth)[0])
    measured = evaluate_against_reference(result.mesh, truth, samples=20_000)
    assert measured["model_to_reference"]["max"] <= 0.001      # issue 4's bound, within a factor of 2


def test_crease_gaps_see_an_occlusion_wider_than_r_max_and_where_it_leaves_the_model_open():
    truth, scan = holed_scan("tower", 0)     # one hole takes a crease of the tower's walls
    bare = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=0))
    spacing = 0.07
    r_max = 0.04 * truth.diagonal
    assert crease_gaps(truth, bare, spacing).largest() < 0.25 * r_max
    gaps = crease_gaps(truth, scan, spacing)
    assert gaps.largest() > r_max
    wide = gaps.samples[np.argmax(gaps.gaps)]
    # a model open only beside that crease gap is open where the issue allows it; open elsewhere, not
    near = PolygonMesh(np.array([wide, wide + [0.1, 0, 0], wide + [0, 0.1, 0]]), [[0, 1, 2]])
    far = PolygonMesh(np.array([wide + 20, wide + [20.1, 20, 20], wide + [20, 20.1, 20]]), [[0, 1, 2]])
    assert gaps.open_edges_explained(near, r_max) and not gaps.open_edges_explained(far, r_max)
