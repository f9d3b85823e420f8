"""The dormer house's chimney under occlusion holes and outliers (issues 3 and 4).

Seed 1 of accept_snap's holed scan loses the chimney's front to a hole's edge: RANSAC once took
both flanks (0.6 m apart under 0.09 m noise) as one shape whose refitted plane their normals
disowned; phase 1 then has to find the flanks apart and the front beside the back, and closing has
to weld the few centimetres snapping left between the chimney's corners and seat it on its roof.
"""

from __future__ import annotations

import functools

import numpy as np

from snapwright.evaluate.faces import truth_regions
from snapwright.geometry import closed_by_index
from snapwright.io import PolygonMesh
from snapwright.recon import reconstruct
from snapwright.recon.ransac import RansacSettings, _robust_members, Alive, segment_planes
from snapwright.recon.small_faces import parallel_layers
from snapwright.snap.close import boundary_loops, cap_planar_loops, drop_open_fragments, weld_open_fragments
from snapwright.summary import mean_spacing
from snapwright.synth import ScanSettings, make_building, simulate_scan

CUBE = np.array([(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=float)
SIDES = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [1, 3, 7, 5], [3, 2, 6, 7], [2, 0, 4, 6]]


@functools.cache
def _holed_dormer():
    truth = make_building("dormer", 1, details=False)
    return truth, simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=1, holes=3, outliers=0.01))


def _flanks(rng, gap=0.6, size=(0.9, 2.4), spacing=0.06, noise=0.09):
    """Two parallel faces ``gap`` apart across x, facing away from each other (a chimney's flanks):
    (points, normals, side) with side 0 / 1."""
    count = int(size[0] * size[1] / spacing ** 2)
    sides = []
    for side, x in enumerate((0.0, gap)):
        flat = rng.uniform(0, 1, (count, 2)) * size
        sides.append(np.column_stack([x + rng.normal(0, noise, count), flat]))
    points = np.vstack(sides)
    normals = np.repeat([[-1.0, 0, 0], [1.0, 0, 0]], count, axis=0)
    return points, normals, np.repeat([0, 1], count)


def test_a_shape_whose_points_disown_its_refitted_plane_is_no_shape():
    rng = np.random.default_rng(3)
    points, normals, _ = _flanks(rng)
    # both flanks are within the normal cone of x; their least-squares plane is not (its narrowest
    # spread runs along y, narrower than the gap): such a shape is refused, the points stay free
    settings = RansacSettings(epsilon=0.25, cluster_epsilon=0.33, min_points=100)
    members = np.arange(len(points))
    kept, _, _ = _robust_members(members, points, normals, Alive(members, points, normals), settings, rng)
    assert len(kept) == 0
    # two layers facing the same way (roofs at two heights) or unoriented normals say no solid:
    # the shape stays as found
    for turned in (np.abs(normals), normals * rng.choice([-1.0, 1.0], (len(normals), 1))):
        kept, _, _ = _robust_members(members, points, turned, Alive(members, points, turned), settings, rng)
        assert len(kept) == len(members)


def test_two_parallel_layers_split_at_their_gap():
    rng = np.random.default_rng(4)
    points, normals, side = _flanks(rng)
    index = np.arange(len(points)) + 100
    first, second = parallel_layers(points, normals, index)
    assert np.mean(side[first - 100] == 0) > 0.99 and np.mean(side[second - 100] == 1) > 0.99
    assert parallel_layers(np.zeros((5, 3)), normals[:5], index[:5]) == []   # all level: no split
    # unoriented normals (PCA's, either sign) do not tell two sides of a solid from two roofs
    unoriented = normals * rng.choice([-1.0, 1.0], len(normals))[:, None]
    assert parallel_layers(points, unoriented, index) == []


def test_the_occluded_chimneys_faces_become_segments():
    truth, scan = _holed_dormer()
    settings = RansacSettings(0.01 * scan.diagonal, 5 * mean_spacing(scan.points), max(12, int(0.003 * len(scan))))
    labels, planes = segment_planes(scan.points, scan.normals, settings)
    face = scan.attributes["face"]
    # the chimney: the truth's faces within its box (0.6 x 0.6 m standing on the back roof)
    chimney = [k for k, f in enumerate(truth.faces)
               if np.all((truth.vertices[f] >= [6.3, 5.6, 6.9]) & (truth.vertices[f] <= [7.0, 6.3, 9.3]))]
    found = set()
    for segment, (normal, _) in enumerate(planes):
        mine = labels == segment
        # every segment is owned by its points' normals (no plane across a chimney's flanks)
        assert np.median(np.abs(scan.normals[mine] @ normal)) > 0.9, f"segment {segment}"
        main = np.bincount(face[mine][face[mine] >= 0]).argmax()
        found.add(int(main))
    assert len(chimney) == 5 and set(chimney) <= found


def test_the_occluded_chimney_closes_on_its_roof():
    truth, scan = _holed_dormer()
    result = reconstruct(scan)
    assert result.snapping["watertight"] and result.snapping["fragments_dropped"] == 0
    assert result.snapping["seated_on_faces"] >= 1
    # the chimney is there (12 polygons of 17 when it was dropped); with the regularized planes one
    # cut corner of a flank is closed by a cap of its own
    assert len(truth_regions(truth)[0]) <= len(set(result.mesh.objects)) <= len(truth_regions(truth)[0]) + 1


def test_cracks_of_an_open_fragment_are_welded_and_it_is_kept():
    # a big closed box and, apart from it, a small cube whose corner 7 was left as two vertices
    # 1 mm apart by two of its sides: welded within the tolerance it is closed and stays
    big = CUBE * 10 + [20, 0, 0]
    crack = CUBE[7] + [0.001, 0, 0]
    vertices = np.vstack([CUBE, [crack], big])
    faces = [list(f) for f in SIDES]
    faces[1] = [4, 5, 8, 6]          # the top uses the cracked copy of corner 7
    faces += [list(np.add(f, 9)) for f in SIDES]
    mesh = PolygonMesh(vertices, faces, objects=[f"polygon_{k}" for k in range(len(faces))])
    assert not closed_by_index(mesh) and drop_open_fragments(mesh)[1] == 6
    welded, merged = weld_open_fragments(mesh, 0.01)
    assert merged == 1 and closed_by_index(welded) and drop_open_fragments(welded)[1] == 0
    # a crack wider than the tolerance is left to be dropped
    assert weld_open_fragments(mesh, 0.0005)[1] == 0


def test_an_open_triangle_in_a_polygons_plane_is_its_cut_corner():
    # a unit cube whose +x side lost its corner at (1, 1, 1): the triangle left open lies in that
    # side's plane and joins it instead of becoming a cap of its own
    faces = [list(f) for f in SIDES]
    faces[3] = [1, 3, 5]              # +x side: (1,0,0) (1,1,0) (1,0,1); its corner 7 cut off
    mesh = PolygonMesh(CUBE, faces, objects=[f"polygon_{k}" for k in range(len(faces))])
    loops = boundary_loops(mesh)
    assert len(loops) == 1 and len(loops[0]) == 3
    closed, caps, seated, corners = cap_planar_loops(mesh, 0.01)
    assert closed_by_index(closed) and caps == 0 and corners == 1
    assert closed.objects[-1] == "polygon_3"
