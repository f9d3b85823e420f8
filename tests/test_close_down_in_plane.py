"""Closing the bottom of an occluded model (issue 4, holes): walls hung below a wall polygon's
open edges lie in that polygon's plane (snap.extrude.close_down), so they join it; small pieces
left open and touching nothing are dropped (snap.close.drop_open_fragments)."""

from __future__ import annotations

import numpy as np

from snapwright.evaluate.faces import truth_regions
from snapwright.geometry import closed_by_index
from snapwright.io import PolygonMesh
from snapwright.recon import reconstruct
from snapwright.snap.close import boundary_loops, drop_open_fragments, join_coplanar_closures
from snapwright.snap.extrude import close_down
from snapwright.synth import ScanSettings, make_building, simulate_scan

LEAN = 0.02   # the +x wall leans in by this much per unit height: x = 1 + LEAN (1 - z)


def box_with_a_lost_foot() -> PolygonMesh:
    """A unit box, open at the bottom, whose +x wall leans and whose -y and +x walls lost their
    foot at the corner they share (x > 0.7 of the -y wall and y < 0.4 of the +x wall, below z = 0.3)."""
    def on_plus_x(y, z):
        return (1 + LEAN * (1 - z), y, z)
    v = np.array([(0, 0, 0), (0.7, 0, 0), (0.7, 0, 0.3), on_plus_x(0, 0.3),   # 0-3: -y wall's notch
                  on_plus_x(0.4, 0.3), on_plus_x(0.4, 0), on_plus_x(1, 0),     # 4-6: +x wall's notch
                  (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)])      # 7; top 8-11
    faces = [[0, 1, 2, 3, 9, 8],          # -y
             [5, 6, 10, 9, 3, 4],         # +x, leaning
             [6, 7, 11, 10], [7, 0, 8, 11], [8, 9, 10, 11]]
    return PolygonMesh(v, faces, objects=[f"polygon_{k}" for k in range(len(faces))])


def test_a_lost_wall_foot_is_filled_in_the_walls_planes():
    mesh = box_with_a_lost_foot()
    closed, walls, grounds = close_down(mesh, boundary_loops(mesh), ground=0.0, band=0.1)
    assert closed_by_index(closed) and walls == 2 and grounds == 1
    for face in closed.faces[len(mesh.faces):len(mesh.faces) + walls]:
        corners = closed.vertices[face]
        on_minus_y = np.allclose(corners[:, 1], 0)
        on_plus_x = np.allclose(corners[:, 0], 1 + LEAN * (1 - corners[:, 2]))
        assert on_minus_y != on_plus_x
    # the corner both walls share reaches the ground where both planes do, not straight below
    foot = closed.vertices[len(mesh.vertices):]
    assert np.allclose(foot, [[1 + LEAN, 0, 0]])
    joined, count = join_coplanar_closures(closed, 1e-9)
    assert count == 2 and set(joined.objects) == {f"polygon_{k}" for k in range(5)} | {"ground"}


def test_a_small_open_piece_touching_nothing_is_dropped():
    cube = np.array([(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=np.float64)
    sides = [[0, 1, 5, 4], [1, 3, 7, 5], [3, 2, 6, 7], [2, 0, 4, 6], [0, 2, 3, 1], [4, 5, 7, 6]]
    # two small triangles apart from the cube, disagreeing in orientation across their shared edge
    piece = np.array([(3, 0, 0), (3.1, 0, 0), (3, 0.1, 0), (3, 0, 0.1)])
    faces = sides + [[8, 9, 10], [8, 9, 11]]
    mesh = PolygonMesh(np.vstack([cube, piece]), faces, objects=[f"polygon_{k}" for k in range(8)])
    kept, dropped = drop_open_fragments(mesh)
    assert dropped == 2 and closed_by_index(kept) and len(kept.faces) == 6
    # a closed small piece stays, and so does an open building (the largest piece)
    small_cube = PolygonMesh(np.vstack([cube, cube * 0.1 + 3]), sides + [list(np.add(f, 8)) for f in sides])
    assert drop_open_fragments(small_cube)[1] == 0
    open_box = PolygonMesh(cube, sides[:5])
    assert drop_open_fragments(open_box)[1] == 0


def test_an_occluded_wall_foot_joins_its_walls():
    # mono-pitch seed 1 with holes: a hole at the back right corner's foot, under leaning walls;
    # hung straight down, its walls stood 0.4-1.7 mm off the walls' planes as three polygons more
    truth = make_building("mono-pitch", 1, details=False)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=1, holes=3, outliers=0.01))
    result = reconstruct(scan)
    assert result.snapping["watertight"]
    assert len(set(result.mesh.objects)) == len(truth_regions(truth)[0])

