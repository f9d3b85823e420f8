"""Occluded scans closed with the truth's faces (issue 4, holes and outliers): a cap in a face's
plane within what the face's points fix joins it, a thin plate's plane follows its points' normals,
and no wall is extruded under a face that already stands on the ground."""

from __future__ import annotations

import numpy as np
import pytest

from snapwright.evaluate.faces import truth_regions
from snapwright.geometry import closed_by_index, newell_normal
from snapwright.io import PolygonMesh
from snapwright.recon import reconstruct
from snapwright.recon.small_faces import plate_plane
from snapwright.snap.close import boundary_loops, join_coplanar_closures
from snapwright.snap.extrude import close_down
from snapwright.snap.plane_error import height_standard_error
from snapwright.synth import ScanSettings, make_building, simulate_scan


def test_the_planes_standard_error_is_that_of_a_least_squares_prediction():
    rng = np.random.default_rng(3)
    normal = np.array([0.0, -0.6, 0.8])
    u, v = np.array([1.0, 0.0, 0.0]), np.cross(normal, [1.0, 0.0, 0.0])
    flat = rng.uniform(-1, 1, (400, 2)) * [2.0, 0.5]
    points = flat[:, :1] * u + flat[:, 1:] * v + 5.0 * normal
    at = np.array([[0.0, 0.0, 0.0], 3.0 * u, 2.0 * v]) + 5.0 * normal
    # height = a + b u + c v by least squares: its prediction variance sigma^2 x (X^T X)^-1 x
    design = np.column_stack([np.ones(len(flat)), flat - flat.mean(axis=0)])
    places = np.column_stack([np.ones(3), np.array([[0, 0], [3, 0], [0, 2]]) - flat.mean(axis=0)])
    expected = 0.1 * np.sqrt(np.einsum("ki,ij,kj->k", places, np.linalg.inv(design.T @ design), places))
    found = height_standard_error(points, normal, 0.1, at)
    assert found == pytest.approx(expected, rel=1e-9)
    assert found[0] == pytest.approx(0.1 / np.sqrt(400), rel=0.05) and found[1] > 2 * found[0]
    assert np.isinf(height_standard_error(points[:2], normal, 0.1, at)).all()


def flank_with_cap(off: float, group: str = "cap") -> PolygonMesh:
    """A flank in the plane x = 0 (facing +x) and, on its edge (0, 1, 0) - (0, 1, 1), a closing
    triangle whose far corner stands ``off`` out of that plane."""
    v = np.array([(0, 0, 0), (0, 1, 0), (0, 1, 1), (0, 0, 1), (off, 2, 0.5)], dtype=np.float64)
    faces = [[0, 1, 2, 3], [2, 1, 4]]
    return PolygonMesh(v, faces, ["wall", group], ["polygon_0", f"{group}_0"])


def test_a_cap_off_a_faces_plane_by_less_than_its_points_fix_joins_it():
    mesh = flank_with_cap(3e-4)
    assert newell_normal(mesh.vertices[mesh.faces[1]]) @ [1, 0, 0] > 0.99
    _, count = join_coplanar_closures(mesh, 1e-5)
    assert count == 0                       # beyond the welding round-off

    def slack(name, at):                    # a plane fixed to 1 mm there
        assert name == "polygon_0"
        return np.full(len(at), 1e-3)
    joined, count = join_coplanar_closures(mesh, 1e-5, slack)
    assert count == 1 and joined.objects == ["polygon_0", "polygon_0"] and joined.groups[1] == "wall"
    _, count = join_coplanar_closures(flank_with_cap(3e-3), 1e-5, slack)
    assert count == 0                       # a face of its own where the points say so
    _, count = join_coplanar_closures(flank_with_cap(3e-4, "wall"), 1e-5, slack)
    assert count == 0                       # extruded walls keep the welding tolerance


def test_a_plates_plane_follows_its_normals_where_its_faces_extents_differ():
    # a side parapet 0.12 thick along x: the outer face runs on down the slab's end, the inner one
    # lost its lower front part to an occlusion; noise 0.1
    rng = np.random.default_rng(5)
    outer = np.column_stack([np.full(600, 0.12), rng.uniform(0, 1.2, 600), rng.uniform(-0.2, 1.0, 600)])
    inner = np.column_stack([np.zeros(300), rng.uniform(0.7, 1.2, 300), rng.uniform(0.5, 1.0, 300)])
    points = np.vstack([outer, inner]) + rng.normal(0, 0.1, (900, 3))
    normals = np.vstack([np.tile([1.0, 0, 0], (600, 1)), np.tile([-1.0, 0, 0], (300, 1))])
    centred = points - points.mean(axis=0)
    through_both = np.linalg.eigh(centred.T @ centred)[1][:, 0]
    assert np.degrees(np.arccos(abs(through_both[0]))) > 4
    normal, offset = plate_plane(points, normals, np.array([0.9, 0.1, 0.4]))
    assert normal == pytest.approx([1, 0, 0], abs=1e-12)
    assert offset == pytest.approx(0.06, abs=0.03)


def test_no_wall_is_extruded_under_a_face_on_the_ground():
    # a tent: four sloped faces down to the ground at z = 0, open underneath
    v = np.array([(0, 0, 0), (4, 0, 0), (4, 3, 0), (0, 3, 0), (2, 1.5, 1)], dtype=np.float64)
    faces = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]]
    mesh = PolygonMesh(v, faces, ["roof"] * 4, [f"polygon_{k}" for k in range(4)])
    closed, walls, grounds = close_down(mesh, boundary_loops(mesh), 0.0, 0.1)
    assert walls == 0 and grounds == 1 and len(closed.vertices) == 5 and closed_by_index(closed)
    # lifted by 5 cm, the same tent stands on walls of that height
    lifted = PolygonMesh(v + [0, 0, 0.05], faces, ["roof"] * 4, [f"polygon_{k}" for k in range(4)])
    closed, walls, _ = close_down(lifted, boundary_loops(lifted), 0.0, 0.1)
    assert walls == 4 and closed_by_index(closed)


@pytest.mark.parametrize("kind, seed", [
    ("dormer", 1),      # a chimney flank's corner in an occlusion hole, capped in the flank's plane
    ("balconies", 0),   # a side parapet's faces cut unevenly by a hole: its plane tilted past 10 degrees
])
def test_occluded_scans_close_with_the_truths_faces(kind, seed):
    truth = make_building(kind, seed, details=False)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=seed, holes=3, outliers=0.01))
    result = reconstruct(scan)
    assert result.snapping["watertight"]
    assert len(set(result.mesh.objects)) == len(truth_regions(truth)[0])
