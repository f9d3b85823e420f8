"""O-Snap snapping: pruning configurations of the thesis's Figures 5.4, 5.5 and 5.8, the motion
model, the optimizer closing a soup, and the whole reconstruction against ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from snapwright.evaluate import evaluate_against_reference
from snapwright.evaluate.faces import truth_regions
from snapwright.geometry import edge_use_counts, newell_normal
from snapwright.io import PolygonMesh
from snapwright.model import PlanarPolygon, Plane
from snapwright.recon import reconstruct
from snapwright.snap import SnapSettings, Soup, model_polygons, snap, snap_polygons
from snapwright.snap.optimize import helical_motion
from snapwright.snap.prune import global_prune, local_prune
from snapwright.snap.search import Matches
from snapwright.synth import ScanSettings, make_building, simulate_scan


def polygon(*corners, segment=0) -> PlanarPolygon:
    """A planar polygon through 3D corners given counter-clockwise seen from outside."""
    ring = np.asarray(corners, dtype=np.float64)
    normal = newell_normal(ring)
    plane = Plane(normal, float(normal @ ring[0]))
    return PlanarPolygon(plane, plane.to_2d(ring), [], segment)


def vertex(soup: Soup, index: int, point) -> int:
    """The soup vertex of polygon ``index`` at ``point``."""
    members = np.flatnonzero(soup.polygon == index)
    return int(members[np.argmin(np.linalg.norm(soup.positions()[members] - point, axis=1))])


def edge(soup: Soup, index: int, start, end) -> int:
    a, b = vertex(soup, index, start), vertex(soup, index, end)
    return a if soup.succ[a] == b else b


def pairs(array: np.ndarray) -> set[frozenset]:
    return {frozenset(map(int, row)) for row in array}


# A parapet: inner face P (x = 0), a thin top C (z = H, 0 <= x <= T), outer face Q (x = T).
H, T, L = 1.0, 0.1, 4.0
PARAPET = [polygon((0, 0, 0), (0, 0, H), (0, L, H), (0, L, 0), segment=0),
           polygon((0, 0, H), (T, 0, H), (T, L, H), (0, L, H), segment=1),
           polygon((T, 0, 0), (T, L, 0), (T, L, H), (T, 0, H), segment=2)]


def test_figure_5_4_a_match_jumping_a_thin_polygon_is_pruned():
    soup = Soup.from_polygons(PARAPET)
    p, c1 = vertex(soup, 0, (0, 0, H)), vertex(soup, 1, (0, 0, H))
    c2, q = vertex(soup, 1, (T, 0, H)), vertex(soup, 2, (T, 0, H))
    matches = Matches(vv=np.array([[p, c1], [c2, q], [p, q]]))
    kept, report = global_prune(soup, matches, soup.positions())
    assert pairs(kept.vv) == {frozenset((p, c1)), frozenset((c2, q))}
    assert report["global cycle"] == 1


def test_figure_5_5_a_vertex_edge_match_that_would_collapse_the_top_is_pruned():
    soup = Soup.from_polygons(PARAPET)
    p = vertex(soup, 0, (0, 0, H))
    c1, c1_far = vertex(soup, 1, (0, 0, H)), vertex(soup, 1, (0, L, H))
    c2, c2_far = vertex(soup, 1, (T, 0, H)), vertex(soup, 1, (T, L, H))
    q, q_far = vertex(soup, 2, (T, 0, H)), vertex(soup, 2, (T, L, H))
    top_of_q = edge(soup, 2, (T, 0, H), (T, L, H))
    correct = [[p, c1], [vertex(soup, 0, (0, L, H)), c1_far], [c2, q], [c2_far, q_far]]
    # p lies (nearly) over Q's top edge: a vertex-edge match across C, false
    matches = Matches(vv=np.array(correct), ve=np.array([[p, top_of_q]]))
    kept, report = global_prune(soup, matches, soup.positions())
    assert len(kept.ve) == 0 and report["global cycle"] == 1
    assert pairs(kept.vv) == pairs(np.array(correct))


def test_figure_5_8_a_chain_over_two_thin_polygons_is_verified_geometrically():
    # a step: P (x = 0) up to H, C1 on top (z = H), C2 down the riser (x = T), Q the lower tread
    s = 0.1
    soup = Soup.from_polygons([
        polygon((0, 0, 0), (0, 0, H), (0, L, H), (0, L, 0), segment=0),
        polygon((0, 0, H), (T, 0, H), (T, L, H), (0, L, H), segment=1),
        polygon((T, 0, H - s), (T, L, H - s), (T, L, H), (T, 0, H), segment=2),
        polygon((T, 0, H - s), (3, 0, H - s), (3, L, H - s), (T, L, H - s), segment=3)])
    p, q = vertex(soup, 0, (0, 0, H)), vertex(soup, 3, (T, 0, H - s))
    chain = [[p, vertex(soup, 1, (0, 0, H))],
             [vertex(soup, 1, (T, 0, H)), vertex(soup, 2, (T, 0, H))],
             [vertex(soup, 2, (T, 0, H - s)), q]]
    matches = Matches(vv=np.array(chain + [[p, q]]))
    kept, report = global_prune(soup, matches, soup.positions())
    # two constraint edges on the cycle: no cycle test fires, the induced matches do
    assert report["global cycle"] == 0 and report["global induced"] == 1
    assert pairs(kept.vv) == pairs(np.array(chain))


def chimney() -> list[PlanarPolygon]:
    """The four sides of the dormer house's chimney (0.6 m wide) as phase 1 gives them (seed 0,
    moved to the origin): a few cm apart, and the +x side lost its top back corner (its outline
    runs from 2.6 m up, 0.15 m behind the back side, straight to the top front corner)."""
    return [polygon((0.53, 0, 3.53), (-0.06, 0.01, 3.52), (0.02, 0.02, 0.3), (0.62, 0, 0.57), segment=0),  # -y
            polygon((0.01, 0.61, 0), (-0.05, 0.61, 3.46), (0.6, 0.6, 3.47), (0.57, 0.6, 0), segment=1),    # +y
            polygon((0, 0.59, 0.04), (0.01, 0, 0.38), (0, 0.01, 3.27), (-0.01, 0.53, 3.49), segment=2),   # -x
            polygon((0.59, 0.56, 0.05), (0.59, 0.75, 2.57), (0.61, 0.03, 3.57), (0.6, -0.01, 0.4), segment=3)]  # +x


def test_an_induced_match_between_the_two_sides_of_a_thin_part_is_pruned():
    # the +x side's top front corner r is the closest vertex of the front's top right corner f
    # and of the back's b: the chain f - r - b would pull front and back, which face opposite
    # ways 0.6 m apart, together at the top (thesis 5.5.1's induced matches, Figure 5.8)
    soup = Soup.from_polygons(chimney())
    f, b = vertex(soup, 0, (0.53, 0, 3.53)), vertex(soup, 1, (0.6, 0.6, 3.47))
    r = vertex(soup, 3, (0.61, 0.03, 3.57))
    kept, report = global_prune(soup, Matches(vv=np.array([[f, r], [r, b]])), soup.positions())
    assert pairs(kept.vv) == {frozenset((f, r))} and report["global induced"] == 1


def test_small_polygons_of_a_thin_part_keep_their_planes_when_an_outline_lost_a_corner():
    # r_max = 0.04 D of the dormer house is longer than the chimney is wide; before, snapping
    # pulled its back side 17 degrees off its plane
    soup = Soup.from_polygons(chimney())
    fitted = soup.normals().copy()
    state = snap(soup, SnapSettings(r_max=0.73, length_unit=0.61))
    turned = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", soup.normals(), fitted), -1, 1)))
    assert turned.max() < 1.0, turned
    # the corners that are there still meet: front and back each to the -x side at the top
    positions = soup.positions()
    for side, corner in ((0, (-0.06, 0.01, 3.52)), (1, (-0.05, 0.61, 3.46))):
        partner = vertex(soup, 2, positions[vertex(soup, side, corner)])
        assert np.linalg.norm(positions[partner] - positions[vertex(soup, side, corner)]) < 1e-3
    assert state.report["pruned"]["global induced"] >= 1


def test_a_vertex_face_match_that_would_tilt_a_parallel_polygon_is_pruned():
    # a balcony: the slab's bottom B (a triangle, as phase 1 gave it: its front left corner lies
    # far from B's other edges, so r(p) = r_max) meets the slab's front P at that corner and
    # reaches the facade F within r_max; F and P are parallel 1.1 m apart, so pulling P's corner
    # onto F would tilt one of them
    facade = polygon((0, 0, 0), (6, 0, 0), (6, 0, 6), (0, 0, 6), segment=0)              # -y
    front = polygon((0.6, -1.1, 2.9), (3.5, -1.1, 2.9), (3.5, -1.1, 4.1), (0.6, -1.1, 4.1), segment=1)
    bottom = polygon((3.8, 0.2, 2.88), (0.62, -1.08, 2.88), (3.4, -1.2, 2.88), segment=2)  # -z
    soup = Soup.from_polygons([facade, front, bottom])
    corner, p = vertex(soup, 2, (0.62, -1.08, 2.88)), vertex(soup, 1, (0.6, -1.1, 2.9))
    back = vertex(soup, 2, (3.8, 0.2, 2.88))
    matches = Matches(vv=np.array([[p, corner]]), vf=np.array([[corner, 0], [back, 0]]))
    kept, report = global_prune(soup, matches, soup.positions())
    assert pairs(kept.vv) == {frozenset((p, corner))}
    assert kept.vf.tolist() == [[back, 0]] and report["global vertex-face"] == 1


def test_a_vertex_face_match_pulling_a_chained_vertex_beyond_its_reach_is_pruned():
    # the dormer house, seed 2: the dormer roof's apex D overshoots the main ridge (y = 4) onto
    # the back slope's plane and matches the back slope's face; it also matches the apex H of the
    # dormer's hole in the front slope, 0.19 m below the ridge. Both would land on the back plane,
    # so H on the ridge line, further than its r(p) (half its distance to its own ridge edge):
    # the dormer's ridge was tilted up to the main ridge (max 0.0037 of the diagonal)
    def front_z(y):
        return (2.4 + 0.6 * y) / 0.8

    apex = (5, 4.1, (7.2 - 0.6 * 4.1) / 0.8)
    back = polygon((0, 4, 6), (10, 4, 6), (10, 8, 3), (0, 8, 3), segment=0)
    front = polygon((0, 0, 3), (10, 0, 3), (10, 4, 6), (0, 4, 6), segment=1)
    hole = np.array([(4, 2, front_z(2)), (5, 3.85, front_z(3.85)), (6, 2, front_z(2))])
    front = PlanarPolygon(front.plane, front.exterior, [front.plane.to_2d(hole)], 1)
    dormer = polygon((4, 1.5, 4.6), (6, 1.5, 4.6), apex, segment=2)
    soup = Soup.from_polygons([back, front, dormer])
    top, corner, eave = vertex(soup, 2, apex), vertex(soup, 1, hole[1]), vertex(soup, 2, (4, 1.5, 4.6))
    # the eave's match onto the front slope chains no other vertex: it stays
    matches = Matches(vv=np.array([[top, corner]]), vf=np.array([[top, 0], [eave, 1]]))
    kept, report = global_prune(soup, matches, soup.positions())
    assert pairs(kept.vv) == {frozenset((top, corner))}
    assert kept.vf.tolist() == [[eave, 1]] and report["global vertex-face"] == 1


def test_local_pruning_keeps_one_partner_per_polygon():
    soup = Soup.from_polygons([
        polygon((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), segment=0),
        polygon((1.01, 0, 0), (1.01, 0, -1), (1.01, 0.02, -1), (1.01, 0.02, 0), segment=1)])
    p = vertex(soup, 0, (1, 0, 0))
    near, far = vertex(soup, 1, (1.01, 0, 0)), vertex(soup, 1, (1.01, 0.02, 0))
    kept, report = local_prune(soup, Matches(vv=np.array([[p, near], [p, far]])), soup.positions())
    assert pairs(kept.vv) == {frozenset((p, near))} and report["local vertex-vertex"] == 1


def test_helical_motion_is_rigid_and_starts_with_the_given_velocity():
    rng = np.random.default_rng(1)
    for _ in range(5):
        c, cbar = rng.normal(size=3) * 0.3, rng.normal(size=3)
        rotation, translation = helical_motion(c, cbar)
        assert np.allclose(rotation @ rotation.T, np.eye(3)) and np.isclose(np.linalg.det(rotation), 1)
        x = rng.normal(size=3)
        small_r, small_t = helical_motion(c * 1e-6, cbar * 1e-6)
        velocity = (small_r @ x + small_t - x) / 1e-6
        assert np.allclose(velocity, cbar + np.cross(c, x), atol=1e-5)


def box_soup(gap: float, seed: int = 0) -> list[PlanarPolygon]:
    """The five visible faces of a 4 x 3 x 2 box, each shrunk by ``gap`` and slightly tilted."""
    rng = np.random.default_rng(seed)
    a, b, h = 4.0, 3.0, 2.0
    faces = [[(0, 0, 0), (a, 0, 0), (a, 0, h), (0, 0, h)], [(a, 0, 0), (a, b, 0), (a, b, h), (a, 0, h)],
             [(a, b, 0), (0, b, 0), (0, b, h), (a, b, h)], [(0, b, 0), (0, 0, 0), (0, 0, h), (0, b, h)],
             [(0, 0, h), (a, 0, h), (a, b, h), (0, b, h)]]
    result = []
    for k, face in enumerate(faces):
        ring = np.asarray(face, dtype=np.float64)
        centre = ring.mean(axis=0)
        ring = centre + (ring - centre) * (1 - gap / np.linalg.norm(ring - centre, axis=1, keepdims=True))
        ring += rng.normal(scale=gap / 10, size=ring.shape)
        result.append(polygon(*ring, segment=k))
    return result


def test_snapping_closes_a_box_soup_and_finds_its_corners():
    soup = box_soup(gap=0.08)
    diagonal = np.sqrt(4 ** 2 + 3 ** 2 + 2 ** 2)
    result = snap_polygons(soup, SnapSettings(r_max=0.04 * diagonal, length_unit=diagonal / 30), ground_z=0.0)
    assert result.report["watertight"], result.report
    assert result.report["faces"] == 6 and result.report["ground_added"]
    corners = np.array([(x, y, z) for x in (0, 4) for y in (0, 3) for z in (0, 2)], dtype=np.float64)
    assert len(result.mesh.vertices) == 8
    error = np.linalg.norm(result.mesh.vertices[:, None] - corners[None], axis=2).min(axis=1)
    assert error.max() < 0.03
    counts = edge_use_counts(result.mesh)
    assert set(counts.values()) == {2}


def test_snapping_keeps_a_thin_slab_thin():
    # a wall slab thinner than r_max: its top must not collapse onto one line
    slab = PARAPET + [polygon((0, 0, 0), (T, 0, 0), (T, 0, H), (0, 0, H), segment=3)]
    shrunk = []
    for p in slab:
        shape = p.shape.buffer(-0.01, join_style="mitre")
        shrunk.append(PlanarPolygon(p.plane, np.asarray(shape.exterior.coords)[:-1], [], p.segment))
    soup = Soup.from_polygons(shrunk)
    area_before = soup.shape(1).area
    snap(soup, SnapSettings(r_max=0.3, length_unit=0.2))
    assert soup.shape(1).area > 0.9 * area_before
    assert soup.shape(1).is_valid


def test_degenerate_step_is_refused_not_folded():
    soup = Soup.from_polygons(box_soup(gap=0.08))
    snap(soup, SnapSettings(r_max=0.2, length_unit=0.2))
    for index in range(soup.polygon_count):
        assert soup.shape(index).is_valid and soup.shape(index).area > 0


@pytest.mark.parametrize("kind", ["gable", "hip", "l-shaped", "mono-pitch", "setback", "tower"])
def test_reconstruction_of_a_bare_house_is_closed_and_accurate(kind):
    """Issue 4's targets on the six simple types (bench/accept_snap.py runs more seeds and the rest)."""
    truth = make_building(kind, 0, details=False)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=0))
    result = reconstruct(scan)
    assert result.snapping["watertight"], result.snapping
    regions, _ = truth_regions(truth)
    assert len(set(result.mesh.objects)) == len(regions)
    measured = evaluate_against_reference(result.mesh, truth, samples=30_000)
    assert measured["model_to_reference"]["mean"] <= 0.0001
    assert measured["model_to_reference"]["max"] <= 0.0005
    assert measured["reference_to_model"]["mean"] <= 0.0001


def test_roof_only_scan_gets_walls_down_to_the_ground():
    truth = make_building("hip", 1, details=False)
    scan = simulate_scan(truth, ScanSettings(noise=0.002, scanners="all", seed=1))
    roofs = scan.normals[:, 2] > 0.3           # what an airborne scanner sees
    from snapwright.io import PointCloud
    result = reconstruct(PointCloud(scan.points[roofs], scan.normals[roofs]), ground_z=0.0)
    assert result.snapping["watertight"] and result.snapping["walls_extruded"] == 4, result.snapping
    measured = evaluate_against_reference(result.mesh, truth, samples=30_000)
    assert measured["model_to_reference"]["max"] <= 0.002
    assert measured["reference_to_model"]["mean"] <= 0.0005


def test_too_few_points_for_planes_give_an_lod1_block():
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(0, 10, 25), rng.uniform(0, 6, 25), rng.uniform(0, 4, 25)])
    from snapwright.io import PointCloud
    result = reconstruct(PointCloud(points), min_points=50)
    assert result.polygons == [] and result.snapping["lod1"]
    counts = edge_use_counts(result.mesh)
    assert set(counts.values()) == {2}
    top = result.mesh.vertices[:, 2].max()
    assert abs(top - np.quantile(points[:, 2], 0.9)) < 1e-9


def test_open_ground_and_no_snap_leave_the_model_open():
    truth = make_building("gable", 0, details=False)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=0, density=40))
    open_bottom = reconstruct(scan, open_ground=True)
    assert not open_bottom.snapping["watertight"] and not open_bottom.snapping["ground_added"]
    soup = reconstruct(scan, snap=False)
    assert soup.snapping is None and len(set(soup.mesh.objects)) == len(soup.soup)


def test_resnap_after_moving_a_vertex_recloses_locally_and_leaves_the_rest_alone():
    diagonal = np.sqrt(4 ** 2 + 3 ** 2 + 2 ** 2)
    settings = SnapSettings(r_max=0.04 * diagonal, length_unit=diagonal / 30)
    far_box = [PlanarPolygon(p.plane.__class__(p.plane.normal, p.plane.offset + 50 * p.plane.normal[0]),
                             p.plane.to_2d(p.plane.to_3d(p.exterior) + [50, 0, 0]), [], p.segment + 10)
               for p in box_soup(gap=0.08, seed=1)]
    soup = Soup.from_polygons(box_soup(gap=0.08) + far_box)
    state = snap(soup, settings)
    far = np.isin(soup.polygon, np.arange(5, 10))
    before_far = soup.positions()[far]
    top = 4                                      # the first box's roof
    corner = int(np.flatnonzero(soup.polygon == top)[0])
    soup.xy[corner] += [0.12, -0.1]              # an edit drags a roof corner off its walls
    from snapwright.snap.snapping import largest_gap, resnap
    again = resnap(soup, state.matches, np.array([top]), settings)
    assert np.array_equal(soup.positions()[far], before_far)     # the other building never moved
    assert largest_gap(soup, again.matches) < 1e-6
    partners = again.matches.vv[(again.matches.vv == corner).any(axis=1)]
    assert len(partners) == 2                   # the corner found both walls again
    assert np.linalg.norm(soup.positions()[partners[:, 0]] - soup.positions()[partners[:, 1]], axis=1).max() < 1e-6


def test_resnap_on_the_neighbourhood_alone_equals_the_resnap_over_the_whole_soup():
    """resnap copies only the polygons around the edit into a soup of its own; the search, the
    pruning and the solve there must give what they give over the whole soup."""
    import dataclasses
    from snapwright.snap.snapping import edit_scope, resnap, resnap_settings
    diagonal = np.sqrt(4 ** 2 + 3 ** 2 + 2 ** 2)
    settings = SnapSettings(r_max=0.04 * diagonal, length_unit=diagonal / 30)
    boxes = []
    for k, shift in enumerate([0.0, 50.0, 100.0]):
        for p in box_soup(gap=0.08, seed=k):
            plane = p.plane.__class__(p.plane.normal, p.plane.offset + shift * p.plane.normal[0])
            boxes.append(PlanarPolygon(plane, plane.to_2d(p.plane.to_3d(p.exterior) + [shift, 0, 0]), [],
                                       p.segment + 5 * k))
    soup = Soup.from_polygons(boxes)
    matches = snap(soup, settings).matches
    top = 9                                      # the middle box's roof
    corner = int(np.flatnonzero(soup.polygon == top)[1])
    soup.xy[corner] += [0.1, 0.12]
    whole = dataclasses.replace(soup, origins=soup.origins.copy(), axes1=soup.axes1.copy(),
                                axes2=soup.axes2.copy(), xy=soup.xy.copy())
    others = ~np.isin(soup.polygon, np.arange(5, 10))
    before = soup.positions()
    local = resnap(soup, matches, np.array([top]), settings)
    assert local.report["polygons"] == 5         # the middle box alone was copied and snapped
    assert np.array_equal(soup.positions()[others], before[others])
    assert local.report["largest_gap"] < 1e-6 and np.linalg.norm(soup.positions()[corner] - before[corner]) > 0.05
    active, frozen, fixed = edit_scope(whole, whole.positions(), matches, np.array([top]), settings.r_max)
    reference = snap(whole, resnap_settings(settings), active=active, frozen=frozen, fixed=fixed)
    assert local.matches.key() == reference.matches.key()
    assert local.report["rounds"] == reference.report["rounds"]
    assert np.abs(soup.positions() - whole.positions()).max() < 1e-9


@pytest.mark.parametrize("extension", [".obj", ".ply"])
def test_written_model_is_watertight_by_its_indices(tmp_path, extension):
    import json
    import subprocess
    import sys
    from snapwright.io import read_mesh
    cloud, model, report = tmp_path / "scan.ply", tmp_path / f"model{extension}", tmp_path / "report.json"
    run = lambda *args: subprocess.run([sys.executable, "-m", "snapwright.cli", *args], capture_output=True, text=True)
    assert run("synth", "hip", "--no-details", "--scanners", "all", "--density", "80", "-o", str(cloud)).returncode == 0
    done = run("reconstruct", str(cloud), "-o", str(model), "--report", str(report))
    assert done.returncode == 0 and "watertight" in done.stdout, done.stdout + done.stderr
    assert set(edge_use_counts(read_mesh(model)).values()) == {2}      # no welding needed to close it
    snapping = json.loads(report.read_text())["snapping"]
    for key in ("matches", "pruned", "rounds", "gauss_newton_steps", "largest_gap", "boundary_edges"):
        assert key in snapping
    assert {"search", "pruning", "optimization"} <= set(snapping["seconds"])


def test_absurd_snapping_parameters_are_refused_or_survived():
    from snapwright.errors import SnapwrightError
    scan = simulate_scan(make_building("gable", 0, details=False), ScanSettings(scanners="all", density=40))
    for bad in (dict(r_max=-1.0), dict(lambda_snap=0.0), dict(ground_z=float("nan"))):
        with pytest.raises(SnapwrightError):
            reconstruct(scan, **bad)
    tiny = reconstruct(scan, r_max=1e-9)          # nothing is close enough to match: open, no crash
    assert not tiny.snapping["watertight"]
    huge = reconstruct(scan, r_max=1e6)           # every vertex a candidate: pruning keeps it sane
    for polygon in huge.polygons:
        assert polygon.shape.is_valid


def test_a_flat_open_loop_gets_a_cap_and_a_lone_polygon_does_not():
    from snapwright.snap.close import cap_planar_loops
    # a box without its top: the flat open loop is capped, closing it
    v = np.array([(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=np.float64)
    sides = [[0, 1, 5, 4], [1, 3, 7, 5], [3, 2, 6, 7], [2, 0, 4, 6], [0, 2, 3, 1]]
    capped, count, _, _ = cap_planar_loops(PolygonMesh(v, sides), 1e-6)
    assert count == 1 and set(edge_use_counts(capped).values()) == {2}
    assert np.allclose(capped.vertices[capped.faces[-1]][:, 2], 1.0)
    assert newell_normal(capped.vertices[capped.faces[-1]])[2] > 0.99      # facing out, up
    # a single square is not closed by doubling it
    alone, count, _, _ = cap_planar_loops(PolygonMesh(v[:4], [[0, 1, 3, 2]]), 1e-6)
    assert count == 0 and len(alone.faces) == 1


def test_a_corner_phase_1_cut_off_a_side_is_given_back_and_the_rest_capped():
    from snapwright.io import PolygonMesh
    from snapwright.snap.close import cap_planar_loops
    # a 1 x 1 x 2 chimney without its top, snapped; its +x side lost the corner at (1, 1, 2):
    # its outline runs from (1, 1, 1.5) on the +y side's edge to (1, 0, 2), so the open loop at
    # the top is flat but for (1, 1, 1.5)
    v = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 2), (1, 0, 2), (1, 1, 2), (0, 1, 2),
                  (1, 1, 1.5)], dtype=np.float64)
    faces = [[0, 1, 5, 4], [2, 3, 7, 6, 8], [3, 0, 4, 7], [1, 2, 8, 5], [0, 3, 2, 1]]
    names = ["polygon_0", "polygon_1", "polygon_2", "polygon_3", "ground"]
    closed, caps, seated, corners = cap_planar_loops(PolygonMesh(v, faces, objects=names), 1e-6)
    assert (caps, seated, corners) == (1, 0, 1)
    assert set(edge_use_counts(closed).values()) == {2}
    side = [closed.vertices[f] for f, o in zip(closed.faces, closed.objects) if o == "polygon_3"]
    assert len(side) == 2 and all(np.allclose(ring[:, 0], 1.0) for ring in side)   # in the side's plane
    assert newell_normal(side[1])[0] > 0.99                                         # facing out like it
    assert np.allclose(closed.vertices[closed.faces[-1]][:, 2], 2.0)                # the top: a flat cap


def test_a_chimney_standing_on_a_roof_opens_the_roof_instead_of_a_cap_inside_the_house():
    from scipy.spatial.transform import Rotation
    from snapwright.io import PolygonMesh
    from snapwright.snap.close import cap_planar_loops
    # a closed 4 x 4 x 2 house; a chimney's walls and top over [1, 2] x [1, 2] reach down onto its
    # roof, whose face knows nothing of them; tilted, so the roof is not level
    house = np.array([(x, y, z) for z in (0, 2) for y in (0, 4) for x in (0, 4)], dtype=np.float64)
    chimney = np.array([(x, y, z) for z in (2, 3) for y in (1, 2) for x in (1, 2)], dtype=np.float64)
    box = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [1, 3, 7, 5], [3, 2, 6, 7], [2, 0, 4, 6]]
    walls_and_top = [[8 + a for a in face] for face in box[1:]]
    tilt = Rotation.from_euler("x", 30, degrees=True)
    vertices = tilt.apply(np.vstack([house, chimney]))
    mesh = PolygonMesh(vertices, box + walls_and_top, objects=[f"polygon_{k}" for k in range(11)])
    closed, caps, seated, _ = cap_planar_loops(mesh, 1e-6)
    assert (caps, seated) == (0, 1)
    assert set(edge_use_counts(closed).values()) == {2}          # one closed solid by vertex index
    roof = [f for f, o in zip(closed.faces, closed.objects) if o == "polygon_1"]
    triangles = [closed.vertices[f[[0, k, k + 1]]] for f in roof for k in range(1, len(f) - 1)]
    roof_area = sum(0.5 * np.linalg.norm(np.cross(t[1] - t[0], t[2] - t[0])) for t in triangles)
    assert roof_area == pytest.approx(16 - 1)                     # the roof less the chimney's footprint
    assert all(newell_normal(closed.vertices[f]) @ tilt.apply([0, 0, 1]) > 0.999 for f in roof)
    import trimesh
    solid = trimesh.Trimesh(closed.vertices, [f[[0, k, k + 1]] for f in closed.faces for k in range(1, len(f) - 1)])
    assert solid.is_watertight and solid.volume == pytest.approx(4 * 4 * 2 + 1)


def test_model_polygons_are_the_written_faces():
    scan = simulate_scan(make_building("l-shaped", 0, details=False), ScanSettings(scanners="all", density=60))
    result = reconstruct(scan)
    assert len(result.polygons) == len(set(result.mesh.objects))
    labels = {p.label for p in result.polygons}
    assert "ground" in labels
    from scipy.spatial import cKDTree
    tree = cKDTree(result.mesh.vertices)
    for polygon in result.polygons:
        assert polygon.shape.is_valid
        distance, _ = tree.query(polygon.exterior_3d())
        assert distance.max() < 1e-6 * scan.diagonal      # every corner is a vertex of the mesh


def test_model_polygons_of_a_face_folded_over_itself_are_its_pieces():
    """A welded face whose ring crosses itself (a bow tie) beside a face of the same polygon: GEOS
    refuses to unite the invalid ring; the model keeps the two triangles it covers, one united with
    the other face, one apart (they meet at the crossing only)."""
    polygon = PlanarPolygon(Plane(np.array([0.0, 0.0, 1.0]), 0.0), np.array([(0, 0), (3, 0), (3, 2), (0, 2)], float))
    soup = Soup.from_polygons([polygon])
    flat = polygon.plane.to_3d(np.array([(0, 0), (2, 2), (2, 0), (0, 2), (3, 0), (3, 2)], float))
    mesh = PolygonMesh(flat, [[0, 1, 2, 3], [2, 4, 5, 1]], ["roof", "roof"], ["polygon_0", "polygon_0"])
    pieces = model_polygons(mesh, soup)
    assert all(p.shape.is_valid for p in pieces)
    assert sorted(p.area for p in pieces) == pytest.approx([1, 1 + 2])
