"""The 2.5D closure of airborne roofs (snap.roofprisms): synthetic roof layouts with analytic
volumes, degenerate input, the airborne test, and real AHN3 clouds that snapping alone leaves open."""

from __future__ import annotations

import numpy as np
import pytest

from shared_data import shared_data
from snapwright.errors import SnapwrightError
from snapwright.geometry import edge_use_counts, newell_normal, triangulate_mesh
from snapwright.io import read_cloud
from snapwright.io.mesh import PolygonMesh
from snapwright.io.pointcloud import PointCloud
from snapwright.model import PlanarPolygon, Plane
from snapwright.model.project import Project
from snapwright.recon import reconstruct
from snapwright.snap import SnapSettings, snap_polygons
from snapwright.snap.roofprisms import bent_faces, cracked_ground, looks_airborne, roof_prisms, stacked_roofs
from snapwright.synth import ScanSettings, make_building, simulate_scan

# x in [0, 10]: a gable (ridge along x at y = 4, eaves 6, ridge 9); x in [10, 18]: a flat roof at 4
# around a courtyard [12, 16] x [2, 6]; x in [18, 26]: a mono-pitch roof z = 3 + y / 4, which
# crosses the flat roof's plane along their common edge x = 18 at y = 4. The ground is z = 0.
SOUTH, NORTH = (lambda x, y: 6 + 0.75 * y), (lambda x, y: 6 + 0.75 * (8 - y))
FLAT, MONO = (lambda x, y: 4.0 + 0 * x), (lambda x, y: 3 + 0.25 * y)
# gable 10 x (8 x 6 + 8 x 3 / 2) + flat (64 - 16) x 4 + mono 64 x mean height 4
VOLUME = 600.0 + 192.0 + 256.0


def roof(height, outline, holes=(), segment=0) -> PlanarPolygon:
    """The roof polygon over the 2D ``outline`` (counter-clockwise from above) on z = height(x, y)."""
    def lift(xy):
        xy = np.asarray(xy, dtype=np.float64)
        return np.column_stack([xy, height(xy[:, 0], xy[:, 1])])
    ring = lift(outline)
    normal = newell_normal(ring)
    plane = Plane(normal, float(normal @ ring.mean(axis=0)))
    return PlanarPolygon(plane, plane.to_2d(ring), [plane.to_2d(lift(h))[::-1] for h in holes], segment)


def layout(gap: float = 0.0, overlap: float = 0.0) -> list[PlanarPolygon]:
    """The four roofs; ``gap`` opens a slit between gable and flat roof, ``overlap`` lets the
    mono-pitch roof reach over the flat one."""
    return [roof(SOUTH, [(0, 0), (10, 0), (10, 4), (0, 4)]),
            roof(NORTH, [(0, 4), (10, 4), (10, 8), (0, 8)]),
            roof(FLAT, [(10 + gap, 0), (18, 0), (18, 8), (10 + gap, 8)], [[(12, 2), (16, 2), (16, 6), (12, 6)]]),
            roof(MONO, [(18 - overlap, 0), (26, 0), (26, 8), (18 - overlap, 8)])]


def volume(mesh) -> float:
    triangles, _ = triangulate_mesh(mesh)
    a, b, c = (mesh.vertices[triangles[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)


def assert_closed_and_oriented(mesh) -> None:
    assert all(count == 2 for count in edge_use_counts(mesh).values())
    directed: dict[tuple[int, int], int] = {}
    for face in mesh.faces:
        assert len(set(face.tolist())) == len(face)
        for a, b in zip(face.tolist(), np.roll(face, -1).tolist()):
            directed[(a, b)] = directed.get((a, b), 0) + 1
    # consistently oriented: every edge is used once each way
    assert all(count == 1 and directed.get((b, a)) == 1 for (a, b), count in directed.items())


def assert_planar_faces(mesh, polygons: list[PlanarPolygon], bound: float) -> None:
    """Roof faces on their input planes, walls vertical, the ground level (within ``bound``)."""
    for face, group, name in zip(mesh.faces, mesh.groups, mesh.objects):
        corners = mesh.vertices[face]
        if name.startswith("polygon_"):
            plane = polygons[int(name.split("_")[1])].plane
            assert np.abs(plane.distance(corners)).max() <= bound, name
        elif group == "wall":
            normal = newell_normal(corners)
            assert abs(normal[2]) <= 1e-9, name
            assert np.abs((corners - corners[0]) @ normal).max() <= bound, name
        else:
            assert group == "ground" and np.ptp(corners[:, 2]) <= bound


def test_exact_layout_gives_the_analytic_solid():
    polygons = layout()
    prisms = roof_prisms(polygons, 0.0, tolerance=1.0)
    mesh = prisms.mesh
    assert_closed_and_oriented(mesh)
    assert_planar_faces(mesh, polygons, 1e-9)
    assert volume(mesh) == pytest.approx(VOLUME, rel=1e-9)
    corners = {tuple(np.round(v, 9)) for v in mesh.vertices}
    assert (18.0, 4.0, 4.0) in corners                  # the edge is split where the planes cross
    ridge_walls = [f for f, g in zip(mesh.faces, mesh.groups) if g == "wall"
                   and np.all(np.abs(mesh.vertices[f][:, 1] - 4) < 1e-9) and mesh.vertices[f][:, 0].max() <= 10]
    assert not ridge_walls                              # the gable halves meet: no wall on the ridge
    ground = [mesh.vertices[f] for f, g in zip(mesh.faces, mesh.groups) if g == "ground"]
    assert all(np.all(ring[:, 2] == 0.0) for ring in ground)
    assert sum(polygon_area(ring) for ring in ground) == pytest.approx(26 * 8 - 16)   # the courtyard is open
    # the step from the gable down to the flat roof is one wall across the ridge, from the flat
    # roof's height (4) up to the eaves (6) and the ridge (9)
    step = [mesh.vertices[f] for f, g in zip(mesh.faces, mesh.groups)
            if g == "wall" and np.all(np.abs(mesh.vertices[f][:, 0] - 10) < 1e-9) and mesh.vertices[f][:, 2].min() > 0]
    assert len(step) == 1 and sorted(set(np.round(step[0][:, 2], 9))) == [4.0, 6.0, 9.0]
    # the gable end at x = 0 is one wall across the ridge
    assert sum(1 for f, g in zip(mesh.faces, mesh.groups)
               if g == "wall" and np.all(np.abs(mesh.vertices[f][:, 0]) < 1e-9)) == 1
    assert not stacked_roofs(mesh)


def test_gaps_and_overlaps_between_roofs_are_closed_on_the_planes():
    polygons = layout(gap=0.3, overlap=0.2)
    rng = np.random.default_rng(3)
    for polygon in polygons:   # outlines a few centimetres off, as snapping leaves them
        polygon.exterior = polygon.exterior + rng.normal(0, 0.02, polygon.exterior.shape)
    prisms = roof_prisms(polygons, 0.0, tolerance=1.0)
    assert_closed_and_oriented(prisms.mesh)
    assert_planar_faces(prisms.mesh, polygons, 1e-6)
    assert volume(prisms.mesh) == pytest.approx(VOLUME, rel=0.02)
    # the slit is filled and the courtyard kept: the ground has the footprint's area
    ground = [prisms.mesh.vertices[f] for f, g in zip(prisms.mesh.faces, prisms.mesh.groups) if g == "ground"]
    assert sum(polygon_area(ring) for ring in ground) == pytest.approx(26 * 8 - 16, rel=0.02)


def polygon_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)))


def test_overlapping_roofs_take_the_plane_their_points_lie_on():
    # a gable drawn over part of a flat roof: the points say the flat roof is there
    polygons = [roof(SOUTH, [(0, 0), (10, 0), (10, 4), (0, 4)]), roof(NORTH, [(0, 4), (10, 4), (10, 8), (0, 8)]),
                roof(FLAT, [(0, 0), (18, 0), (18, 8), (0, 8)])]
    x, y = (grid.ravel() for grid in np.meshgrid(np.linspace(0.25, 17.75, 36), np.linspace(0.25, 7.75, 16)))
    on_flat = np.column_stack([x, y, FLAT(x, y)])
    prisms = roof_prisms(polygons, 0.0, tolerance=1.0, points=on_flat, noise=0.02)
    assert_closed_and_oriented(prisms.mesh)
    assert volume(prisms.mesh) == pytest.approx(18 * 8 * 4, rel=1e-9)
    # points on the gable: the gable; no points at all: the higher plane, the gable again
    z = np.where(x < 10, np.where(y < 4, SOUTH(x, y), NORTH(x, y)), FLAT(x, y))
    on_gable = roof_prisms(polygons, 0.0, tolerance=1.0, points=np.column_stack([x, y, z]), noise=0.02)
    assert volume(on_gable.mesh) == pytest.approx(600 + 8 * 8 * 4, rel=1e-9)
    assert volume(roof_prisms(polygons, 0.0, tolerance=1.0).mesh) == pytest.approx(600 + 8 * 8 * 4, rel=1e-9)


def test_a_hole_welded_onto_its_roofs_outline_is_cut_open():
    # building_14 after the RANSAC change of issue 4: a region's hole lay closer to its outer ring
    # than the weld distance, so the ring ran along an edge and the hole back along it; that edge
    # counted as inside, the outline had a gap and the ground no face. Here: a flat roof with a
    # hole 1e-6 inside its south edge, a lower roof filling the hole
    for gap in (1e-6, 5e-5):   # both within the weld distance (1e-4 x tolerance)
        upper = roof(lambda x, y: 5 + 0 * x, [(0, 0), (10, 0), (10, 10), (0, 10)], [[(2, gap), (2, 2), (4, 2), (4, gap)]])
        lower = roof(lambda x, y: 3 + 0 * x, [(2, 0), (4, 0), (4, 2), (2, 2)], segment=1)
        mesh = roof_prisms([upper, lower], 0.0, tolerance=1.0).mesh
        assert_closed_and_oriented(mesh)
        assert_planar_faces(mesh, [upper, lower], 1e-5)
        assert volume(mesh) == pytest.approx(10 * 10 * 5 - 2 * 2 * 2, rel=1e-5)
        # the lower roof reaches the outline: the ground is one face under both, with no hole
        ground = [mesh.vertices[f] for f, g in zip(mesh.faces, mesh.groups) if g == "ground"]
        assert sum(polygon_area(ring) for ring in ground) == pytest.approx(100, rel=1e-5)


def test_degenerate_input_gives_a_clear_result_or_error():
    flat = roof(lambda x, y: 0 * x, [(0, 0), (1, 0), (1, 1), (0, 1)])
    vertical = PlanarPolygon(Plane(np.array([1.0, 0, 0]), 0.0), np.array([[0, 0], [4, 0], [4, 3], [0, 3.0]]))
    with pytest.raises(SnapwrightError, match="no roof polygon") as refused:
        roof_prisms([vertical, vertical], 0.0, tolerance=1.0)
    assert refused.value.source == "polygons"
    with pytest.raises(SnapwrightError, match="positive length"):
        roof_prisms([flat], -1.0, tolerance=0.0)
    with pytest.raises(SnapwrightError, match="finite height"):
        roof_prisms([flat], float("nan"), tolerance=1.0)
    # one tiny roof still stands as a closed box on the ground
    tiny = roof(lambda x, y: 3 + 0 * x, [(0, 0), (0.05, 0), (0.05, 0.05), (0, 0.05)])
    box = roof_prisms([tiny], 0.0, tolerance=1.0).mesh
    assert_closed_and_oriented(box)
    assert len(box.faces) == 6 and volume(box) == pytest.approx(0.05 * 0.05 * 3)


def test_airborne_scans_are_told_from_terrestrial_ones():
    roofs_and_walls = np.array([[0, 0, 1.0], [0.3, 0, 0.95], [1.0, 0, 0], [0, 1.0, 0]])
    segments = np.array([0, 1, 2, 3])
    # an airborne scan: few points on the two wall segments
    assert looks_airborne(roofs_and_walls, np.repeat([0, 1, 2, 3], [500, 400, 20, 30]), segments)
    # a terrestrial one: most points on walls
    assert not looks_airborne(roofs_and_walls, np.repeat([0, 1, 2, 3], [100, 80, 600, 500]), segments)
    assert not looks_airborne(roofs_and_walls, None, segments)   # without points: half are walls


def test_terrestrial_scans_stay_snapped_and_roof_only_scans_stand_as_prisms():
    # the setback house: an upper roof whose outline comes down onto a lower roof
    truth = make_building("setback", 0)
    scan = simulate_scan(truth, ScanSettings(density=60, noise=0.002, scanners="all"))
    terrestrial = reconstruct(scan)
    assert terrestrial.snapping["closure"] == "snapped" and terrestrial.snapping["watertight"]
    # what an airborne scanner sees of it: the roofs only (and no ground: its height is given)
    roofs = scan.normals[:, 2] > 0.3
    ground = float(truth.vertices[:, 2].min())
    airborne = reconstruct(PointCloud(scan.points[roofs], scan.normals[roofs]), ground_z=ground)
    assert airborne.snapping["closure"] == "2.5d" and airborne.snapping["watertight"]
    assert_closed_and_oriented(airborne.mesh)
    assert volume(airborne.mesh) == pytest.approx(volume(truth), rel=0.02)


def test_stacked_and_bent_models_are_recognised():
    square = np.array([[0, 0, 0], [4, 0, 0], [4, 4, 0], [0, 4, 0.0]])
    lower, upper = square + [0, 0, 3], square * [0.5, 0.5, 1] + [1, 1, 6]
    stacked = PolygonMesh(np.vstack([lower, upper]), [np.arange(4), np.arange(4, 8)])
    assert stacked_roofs(stacked)          # the upper roof stands over the lower one
    assert not stacked_roofs(PolygonMesh(lower, [np.arange(4)]))
    bent = lower.copy()
    bent[2, 2] += 0.01
    assert bent_faces(PolygonMesh(bent, [np.arange(4)]), 1e-3)
    assert not bent_faces(PolygonMesh(bent, [np.arange(4)]), 1e-2)
    assert not bent_faces(stacked, 1e-9)


@pytest.mark.parametrize("width, cracked", [(0.1, True), (4.0, False)])
def test_a_crack_extruded_into_a_courtyard_is_recognised(width, cracked):
    # four ground pieces around a hole of the given width: a crack at tolerance 1, or a courtyard
    lo, hi = 5 - width / 2, 5 + width / 2
    pieces = [[(0, 0), (10, 0), (10, 3), (0, 3)], [(0, 7), (10, 7), (10, 10), (0, 10)],
              [(0, 3), (lo, 3), (lo, 7), (0, 7)], [(hi, 3), (10, 3), (10, 7), (hi, 7)]]
    corners = np.array([(x, y, 0.0) for piece in pieces for x, y in piece])
    mesh = PolygonMesh(corners, [np.arange(4 * k, 4 * k + 4) for k in range(4)], ["ground"] * 4)
    assert cracked_ground(mesh, 1.0) == cracked


# Real AHN3 files that snapping and extrusion leave open (gaps between roof parts, a roof part
# hanging on a corner, a dormer hole touching its roof's outline, a sliver corridor): each must
# come out closed by the 2.5D closure. All 40 single buildings are checked in
# tests/test_reconstruct.py; block_001 (57k points, 30-90 s here) only in bench/bench_city3d.py.
@pytest.mark.parametrize("name", ["building_1", "building_4", "building_10", "building_17", "building_22"])
def test_city3d_buildings_left_open_by_snapping_close_as_2_5d(name, tmp_path):
    cloud = read_cloud(shared_data("city3d") / f"{name}.ply")
    result = reconstruct(cloud)
    assert result.snapping["closure"] == "2.5d" and result.snapping["watertight"]
    assert_closed_and_oriented(result.mesh)
    for polygon in result.polygons:
        assert polygon.area > 0 and polygon.shape.is_valid
    # a project keeps each polygon planar and finds its matches afresh: still closed there
    project = Project.from_reconstruction(tmp_path / "p.snapwright", cloud, result, {})
    try:
        assert project.closed
    finally:
        project.close()


def test_an_airborne_model_no_closure_closes_stands_as_an_lod1_block():
    # the last resort: an airborne scan whose roof gave no polygon (only two walls did) is open
    # after snapping and has nothing for the 2.5D closure to stand on the ground: the LoD1 block
    # of its points stands in, reported as such, and is closed
    south = PlanarPolygon(Plane(np.array([0, -1.0, 0]), 0.0), np.array([[0, 0], [8, 0], [8, 5], [0, 5.0]]), segment=1)
    west = PlanarPolygon(Plane(np.array([-1.0, 0, 0]), 0.0), np.array([[-6, 0], [0, 0], [0, 5], [-6, 5.0]]), segment=2)
    rng = np.random.default_rng(1)
    on_roof = np.column_stack([rng.uniform([0, 0], [8, 6], (800, 2)), 5 + rng.normal(0, 0.01, 800)])
    on_wall = np.column_stack([rng.uniform(0, 8, 20), np.zeros(20), rng.uniform(0.5, 4.5, 20)])
    points, segments = np.vstack([on_roof, on_wall]), np.repeat([0, 1], [800, 20])
    assert looks_airborne(np.array([south.plane.normal, west.plane.normal]), segments, np.array([1, 2]))
    result = snap_polygons([south, west], SnapSettings(0.5, 0.1), ground_z=0.0, points=points,
                           point_segments=segments, noise=0.01)
    assert result.report["closure"] == "lod1" and result.report["lod1"] and result.report["watertight"]
    assert_closed_and_oriented(result.mesh)
    assert np.ptp(result.mesh.vertices[:, 2]) == pytest.approx(5, abs=0.05)
    assert 0.85 * 240 < volume(result.mesh) <= 240 * 1.01   # the concave hull hugs the points
    # snapping that closes the model leaves it as it was: the two walls with a roof are snapped
    flat = roof(lambda x, y: 5 + 0 * x, [(0, 0), (8, 0), (8, 6), (0, 6)])
    closed = snap_polygons([flat], SnapSettings(0.5, 0.1), ground_z=0.0, points=on_roof,
                           point_segments=np.zeros(800, dtype=np.int64), noise=0.01)
    assert closed.report["closure"] != "lod1" and not closed.report["lod1"] and closed.report["watertight"]
