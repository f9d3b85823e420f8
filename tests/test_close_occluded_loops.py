"""Closing open loops an occlusion leaves (issue 4, holes): a notch at a crease, an open loop
along two polygons only, both extended to the crease between the loop's ends
(snap.close.close_to_creases); a loop round several lost sides of a solid, folding into flat
pieces, capped piece by piece (snap.close.cap_folded_loops, then cap_planar_loops)."""

from __future__ import annotations

import numpy as np
import pytest

from snapwright.evaluate import evaluate_against_reference
from snapwright.geometry import closed_by_index
from snapwright.io import PolygonMesh
from snapwright.recon import reconstruct
from snapwright.snap.close import cap_folded_loops, cap_planar_loops, close_to_creases
from snapwright.synth import ScanSettings, make_building, simulate_scan

# the unit cube's corners, x fastest, then y, then z
CUBE = np.array([(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=np.float64)


def notched_cube() -> PolygonMesh:
    """A unit cube whose -y side and top both lost a notch at their crease, out to the +x side:
    the top from (0.6, 0, 1) in to y = 0.3, the side down to z = 0.7. The +x side keeps its corner
    (1, 0, 1), so the loop runs along its two edges there too (a wall's end, as on mono-pitch seed 1)."""
    v = np.vstack([CUBE, [(0.6, 0, 1), (0.6, 0.3, 1), (1, 0.3, 1), (0.6, 0, 0.7), (1, 0, 0.7)]])
    faces = [[0, 1, 12, 11, 8, 4],        # -y, notched
             [1, 3, 7, 10, 5, 12],        # +x, whole, through the notch's ends 10 and 12
             [3, 2, 6, 7], [2, 0, 4, 6], [0, 2, 3, 1],
             [4, 8, 9, 10, 7, 6]]         # top, notched
    return PolygonMesh(v, faces, objects=[f"polygon_{k}" for k in range(6)])


def test_a_notch_at_a_crease_is_filled_out_to_the_crease_in_both_polygons():
    mesh = notched_cube()
    assert not closed_by_index(mesh)
    closed, count = close_to_creases(mesh, 1e-6)
    assert count == 1 and closed_by_index(closed)
    added = closed.faces[len(mesh.faces):]
    owners = closed.objects[len(mesh.faces):]
    assert sorted(owners) == ["polygon_0", "polygon_5"]
    for face, owner in zip(added, owners):
        corners = closed.vertices[face]
        if owner == "polygon_5":     # the top's piece: on z = 1, from the crease to the notch
            assert np.allclose(corners[:, 2], 1) and {0.3, 0.0} <= set(np.round(corners[:, 1], 6))
        else:                        # the side's piece: on y = 0
            assert np.allclose(corners[:, 1], 0) and {0.7, 1.0} <= set(np.round(corners[:, 2], 6))
        # both reach the crease between the loop's ends (0.6, 0, 1) and the cube's corner (1, 0, 1)
        assert {8, 5} <= set(face.tolist())


def test_a_loop_no_two_polygons_hold_is_left_to_the_caps():
    # the top missing altogether: its loop runs along four sides, no two of which hold it
    faces = [[0, 1, 5, 4], [1, 3, 7, 5], [3, 2, 6, 7], [2, 0, 4, 6], [0, 2, 3, 1]]
    mesh = PolygonMesh(CUBE, faces, objects=[f"polygon_{k}" for k in range(5)])
    kept, count = close_to_creases(mesh, 1e-6)
    assert count == 0 and len(kept.faces) == len(faces)


def test_a_notch_whose_fill_would_fold_over_itself_is_not_filled():
    # the top's notch pulled out across the crease: its fill would cross itself
    mesh = notched_cube()
    vertices = mesh.vertices.copy()
    vertices[9] = (0.6, -0.3, 1)
    bent = PolygonMesh(vertices, mesh.faces, objects=mesh.objects)
    _, count = close_to_creases(bent, 1e-6)
    assert count == 0


def cube_without(lost: list[list[int]], moved: dict[int, tuple] | None = None) -> PolygonMesh:
    """The unit cube without the sides ``lost``, some corners ``moved``."""
    sides = [[0, 1, 5, 4], [1, 3, 7, 5], [3, 2, 6, 7], [2, 0, 4, 6], [0, 2, 3, 1], [4, 5, 7, 6]]
    faces = [f for f in sides if f not in lost]
    vertices = CUBE.copy()
    for v, position in (moved or {}).items():
        vertices[v] = position
    return PolygonMesh(vertices, faces, objects=[f"polygon_{k}" for k in range(len(faces))])


def test_a_loop_round_two_lost_sides_is_capped_piece_by_piece():
    # the -x side and the top lost: one open loop of six corners, folded along their shared edge
    mesh = cube_without([[2, 0, 4, 6], [4, 5, 7, 6]])
    cut, count = cap_folded_loops(mesh, 1e-6)
    assert count == 1 and len(cut.faces) == len(mesh.faces) + 1
    piece = cut.vertices[cut.faces[-1]]
    assert np.allclose(piece[:, 0], 0) or np.allclose(piece[:, 2], 1)     # one of the lost sides
    closed, caps, _, _ = cap_planar_loops(cut, 1e-6)                      # the other: a flat loop
    assert caps == 1 and closed_by_index(closed)


def test_a_loop_that_does_not_fold_into_flat_pieces_is_left_open():
    # the top's corner (0, 1, 1) raised: the rest after the one flat piece (the -x side) is not flat
    mesh = cube_without([[2, 0, 4, 6], [4, 5, 7, 6]], moved={6: (0, 1, 1.3)})
    kept, count = cap_folded_loops(mesh, 1e-6)
    assert count == 0 and len(kept.faces) == len(mesh.faces)


@pytest.mark.parametrize("kind, seed, closing, bound", [
    # a hole at the back eave takes a notch 2 m deep out of the roof and the back wall, down to a
    # strip phase 1 cannot keep; snapping meets both at the crease at its two ends: issue 4's
    # bound on the largest model-to-truth distance, within a factor of 2
    ("mono-pitch", 1, "creases_closed", 0.001),
    # a hole thins out both sides of the chimney: phase 1 once found neither and the loop round
    # them was capped fold by fold (0.0035 D); now it finds both apart (recon.small_faces'
    # parallel layers) and the chimney stands closed on its roof, as close as the bare scan's
    # (0.0013 D; bare 0.0011 D)
    ("dormer", 0, "seated_on_faces", 0.002),
])
def test_occluded_scans_close_where_the_gap_is_below_r_max(kind, seed, closing, bound):
    truth = make_building(kind, seed, details=False)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=seed, holes=3, outliers=0.01))
    result = reconstruct(scan)
    assert result.snapping["watertight"] and result.snapping[closing] == 1
    measured = evaluate_against_reference(result.mesh, truth, samples=20_000)
    assert measured["model_to_reference"]["max"] <= bound
