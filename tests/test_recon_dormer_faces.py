"""The dormer's small faces against issue 3's criteria (bench/accept_reconstruct.py, phase 1's
soup): its front wall (a pentagon under its two roof sides) with every corner within 0.01 D, its
roof sides with their own pitch (0.5 degrees steeper than the main roof's on seed 0).

Straightening put the wall's apex 0.2 m down one roof edge (seed 0) and cut a corner into two
(seed 2) while its ring stayed within tolerance of the neighbours' lines: the corners now count as
well (recon.neighbour_corners). A roof side's back edge had the main roof's far side within reach
just beyond the ridge, splitting the back triangle's run in two: that run is dropped. A corner
the lines add within tolerance of the ring is left to the snap (snap.corners).
"""

from __future__ import annotations

import pytest

from snapwright.evaluate import evaluate_against_reference
from snapwright.evaluate.faces import compare_faces, truth_regions
from snapwright.recon import reconstruct
from snapwright.synth import ScanSettings, make_building, simulate_scan


def _dormer_faces(seed: int):
    """(front wall's report, roof sides' reports) of the dormer house's soup, accept_reconstruct's scan."""
    truth = make_building("dormer", seed)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=seed))
    result = reconstruct(scan, snap=False)
    regions, _ = truth_regions(truth)
    reports = {face.region: face for face in compare_faces(result.soup, result.segments, scan, truth)}
    normals = {k: regions[k].plane.normal for k in reports}
    # the roof sides face along x (the main roof's along y); the front wall is the vertical
    # pentagon facing the street
    sides = [reports[k] for k, n in normals.items() if abs(n[0]) > 0.5 and n[2] > 0.5]
    (wall,) = [reports[k] for k, n in normals.items()
               if n[1] < -0.99 and len(regions[k].corners_3d()) == 5]
    return wall, sides


@pytest.mark.parametrize("seed", [0, 2])
def test_the_dormers_front_wall_has_its_five_corners_within_a_hundredth_of_the_diagonal(seed):
    wall, _ = _dormer_faces(seed)
    # before: 0.0115 D (the apex slid down a roof edge) and 0.0124 D with 6 vertices of 5
    assert wall.corner_error <= 0.01
    assert wall.vertices == wall.truth_vertices == 5


def test_the_dormers_roof_sides_keep_their_own_pitch_and_corners():
    _, sides = _dormer_faces(0)
    assert len(sides) == 2
    for side in sides:
        # before: 0.495 degrees, the main roof's pitch
        assert side.normal_degrees <= 0.2
        assert side.corner_error <= 0.01


def test_a_corner_the_neighbours_lines_add_is_left_to_the_snap():
    """Seed 4: the neighbours' lines give a dormer roof the corner at its back triangle that
    straightening cut, within tolerance of its ring. Put back in phase 1 it left a sliver on the
    main roof (19 polygons, max 0.0134 D); left to snap.corners the model has the truth's 18."""
    truth = make_building("dormer", 4, details=False)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=4))
    result = reconstruct(scan)
    assert result.snapping["watertight"] and result.snapping["corners_given_back"] >= 1
    assert len(set(result.mesh.objects)) == len(truth_regions(truth)[0])
    assert evaluate_against_reference(result.mesh, truth, samples=20_000)["model_to_reference"]["max"] < 0.002
