"""Interactive modeling: every edit applies, undoes and redoes exactly, keeps the model closed
where it should, refuses what it cannot do without touching the model, and survives reopening."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from snapwright.errors import SnapwrightError
from snapwright.geometry import edge_use_counts
from snapwright.io import PointCloud, PolygonMesh
from snapwright.model import PlanarPolygon, Plane
from snapwright.model.ops import EditError
from snapwright.model.project import Project
from snapwright.synth.models import building_with_windows

R_MAX = 0.1   # below the windows' 0.25 m recess: windows do not snap onto their facade


@pytest.fixture
def facade(tmp_path):
    """A closed bare gable house (truth faces) with two recessed windows, not yet connected."""
    polygons, groups = building_with_windows("gable", 0, columns=2)
    project = Project.from_polygons(tmp_path / "facade.snapwright", polygons, r_max=R_MAX)
    wall, *windows = groups[0]
    yield project, wall, windows
    project.close()


def roundtrip(project: Project, request: dict) -> dict:
    """Apply, then check that undo gives the exact state before and redo the exact state after."""
    before = project.model.canonical()
    closed_before = project.closed
    result = project.apply(request)
    after = project.model.canonical()
    closed_after = project.closed
    assert after != before, f"{request['op']} changed nothing"
    assert project.store.load_model().canonical() == after      # the file holds what the editor shows
    project.undo()
    assert project.model.canonical() == before
    assert project.closed == closed_before
    project.redo()
    assert project.model.canonical() == after
    assert project.closed == closed_after
    return result


def corners(project: Project, pid: int) -> np.ndarray:
    return np.concatenate(project.model.rings_3d(pid))


def test_connect_window_makes_reveals_and_a_hole_and_closes_the_model(facade):
    project, wall, windows = facade
    assert not project.closed                       # loose windows: their edges are open
    for window in windows:
        roundtrip(project, {"op": "connect", "child": window, "parent": wall})
    model = project.model
    assert len(model.polygons[wall]["holes"]) == 2
    for window in windows:
        assert model.polygons[window]["parent"] == wall
        sides = [p for p in model.polygons.values() if p["side_of"] == window]
        assert len(sides) == 4 and all(s["parent"] == window for s in sides)
        # each reveal runs from the window back to the facade plane, 0.25 m deep
        facade_plane = model.plane(model.polygons[wall]["plane"])
        depth = np.abs(facade_plane.distance(np.concatenate([corners(project, s["id"]) for s in sides])))
        assert depth.max() == pytest.approx(0.25, abs=1e-6) and depth.min() < 1e-6
    assert project.closed
    assert set(edge_use_counts(project.mesh()).values()) == {2}


def test_connecting_again_replaces_the_side_faces(facade):
    project, wall, windows = facade
    project.apply({"op": "connect", "child": windows[0], "parent": wall})
    project.apply({"op": "connect", "child": windows[0], "parent": wall})
    assert len([p for p in project.model.polygons.values() if p["side_of"] == windows[0]]) == 4


def test_select(facade):
    project, wall, _ = facade
    roundtrip(project, {"op": "select", "kind": "polygon", "id": wall})
    assert project.model.state["selection"] == {"kind": "polygon", "id": wall}
    plane = project.model.polygons[wall]["plane"]
    roundtrip(project, {"op": "select", "kind": "plane", "id": plane})
    assert project.model.state["selection"] == {"kind": "plane", "id": plane}


def test_move_vertex_without_snapping_lands_where_dragged(facade):
    project, _, windows = facade
    outer = project.model.polygons[windows[0]]["outer"]
    target = [outer[0][0] - 0.3, outer[0][1] - 0.2]
    roundtrip(project, {"op": "move_vertex", "polygon": windows[0], "vertex": 0, "to": target, "snap": False})
    assert project.model.polygons[windows[0]]["outer"][0] == target


def test_a_small_drag_of_a_corner_snaps_back_closed(facade):
    project, wall, _ = facade
    original = corners(project, wall)
    outer = project.model.polygons[wall]["outer"]
    roundtrip(project, {"op": "move_vertex", "polygon": wall, "vertex": 1,
                        "to": [outer[1][0] + 0.04, outer[1][1] - 0.03]})
    # the dragged corner is pulled back onto its neighbours: the house stays closed
    assert _house_closed(project)
    assert np.abs(corners(project, wall) - original).max() < 0.01


def _house_closed(project: Project) -> bool:
    """Closed but for the loose windows: every edge of the house's own faces is used twice."""
    mesh = project.mesh()
    house = [face for face, name in zip(mesh.faces, mesh.objects)
             if project.model.polygons[int(name.split("_")[1])]["label"] != "window"]
    return set(edge_use_counts(PolygonMesh(mesh.vertices, house)).values()) == {2}


def test_move_edge_and_polygon(facade):
    project, _, windows = facade
    before = np.array(project.model.polygons[windows[0]]["outer"])
    roundtrip(project, {"op": "move_edge", "polygon": windows[0], "edge": 1, "by": [0.1, 0.0], "snap": False})
    after = np.array(project.model.polygons[windows[0]]["outer"])
    assert np.allclose(after[[1, 2]] - before[[1, 2]], [0.1, 0.0]) and np.allclose(after[[0, 3]], before[[0, 3]])
    roundtrip(project, {"op": "move_polygon", "polygon": windows[1], "by": [0.2, -0.1], "snap": False})


def test_add_vertex_on_a_shared_edge_keeps_the_house_closed(facade):
    project, wall, _ = facade
    count = len(project.model.polygons[wall]["outer"])
    roundtrip(project, {"op": "add_vertex", "polygon": wall, "edge": 0})
    assert len(project.model.polygons[wall]["outer"]) == count + 1
    assert _house_closed(project)


def test_remove_vertex(facade):
    project, _, windows = facade
    roundtrip(project, {"op": "remove_vertex", "polygon": windows[0], "vertex": 2, "snap": False})
    assert len(project.model.polygons[windows[0]]["outer"]) == 3
    with pytest.raises(EditError, match="at least 3"):
        project.apply({"op": "remove_vertex", "polygon": windows[0], "vertex": 0})


def test_merge_coplanar_windows_into_their_convex_hull(facade):
    project, _, windows = facade
    area = sum(project.model.shape(w).area for w in windows)
    roundtrip(project, {"op": "merge", "polygons": windows, "snap": False})
    assert windows[1] not in project.model.polygons
    merged = project.model.shape(windows[0])
    assert merged.area > area and merged.convex_hull.area == pytest.approx(merged.area)


def test_merge_refuses_polygons_on_different_planes(facade):
    project, wall, windows = facade
    before = project.model.canonical()
    with pytest.raises(EditError, match="not coplanar"):
        project.apply({"op": "merge", "polygons": [wall, windows[0]]})
    assert project.model.canonical() == before


def test_sketch_replaces_what_it_overlaps_on_its_plane(facade):
    project, wall, _ = facade
    plane = project.model.polygons[wall]["plane"]
    outer = np.array(project.model.polygons[wall]["outer"])
    low, high = outer.min(axis=0), outer.max(axis=0)
    points = [[low[0] + 1, low[1] + 1], [high[0] - 1, low[1] + 1], [high[0] - 1, high[1] - 1]]
    result = roundtrip(project, {"op": "sketch_polygon", "plane": plane, "points": points, "snap": False})
    assert wall not in project.model.polygons
    new = [p for p in result["changed"]["polygon"] if p in project.model.polygons]
    assert len(new) == 1 and project.model.polygons[new[0]]["plane"] == plane


def test_a_sketch_on_a_plane_without_data_snaps_to_its_neighbours(facade):
    project, wall, _ = facade
    plane = project.model.polygons[wall]["plane"]
    exact = project.model.plane(plane).to_2d(project.model.rings_3d(wall)[0])
    project.apply({"op": "delete_polygon", "polygon": wall})
    assert not _house_closed(project)
    rough = exact + np.random.default_rng(3).uniform(-0.04, 0.04, exact.shape)   # coarse clicks
    roundtrip(project, {"op": "sketch_polygon", "plane": plane, "points": rough.tolist()})
    sketched = max(project.model.polygons)      # ids only grow
    assert project.model.polygons[sketched]["plane"] == plane
    assert _house_closed(project)
    placed = np.concatenate(project.model.rings_3d(sketched))
    truth = project.model.plane(plane).to_3d(exact)
    # the clicks were up to 5.7 cm off; snapped corners meet their neighbours near the true corners
    # (the neighbours, with no data to hold them, give way by a fraction of that)
    gaps = np.linalg.norm(placed[:, None] - truth[None], axis=2).min(axis=1)
    clicked = np.linalg.norm(rough - exact, axis=1).max()
    assert gaps.max() < 0.3 * clicked


def test_sketch_plane_hinged_on_an_edge(facade):
    project, wall, _ = facade
    ring = project.model.rings_3d(wall)[0]
    a, b = ring[0], ring[1]
    outward = project.model.plane(project.model.polygons[wall]["plane"]).normal
    point = (a + b) / 2 + 2.0 * outward            # a canopy standing out of the wall
    result = roundtrip(project, {"op": "sketch_plane", "polygon": wall, "edge": 0, "point": point.tolist(),
                                 "snap": False})
    new = [p for p in result["changed"]["polygon"] if p != wall][0]
    rectangle = project.model.rings_3d(new)[0]
    assert len(rectangle) == 4
    # the rectangle is hinged on the edge, walked the other way round, and reaches the point's distance
    assert np.allclose(rectangle[0], b) and np.allclose(rectangle[1], a)
    plane = project.model.plane(project.model.polygons[new]["plane"])
    assert abs(plane.distance(point[None])[0]) < 1e-9
    with pytest.raises(EditError, match="edge's line"):
        project.apply({"op": "sketch_plane", "polygon": wall, "edge": 0, "point": ((a + b) / 2).tolist()})


def test_transform_component_moves_the_building(facade):
    project, wall, windows = facade
    for window in windows:
        project.apply({"op": "connect", "child": window, "parent": wall})
    before = {p: corners(project, p) for p in project.model.polygons}
    matrix = [[1, 0, 0, 2.0], [0, 1, 0, -1.0], [0, 0, 1, 0.5], [0, 0, 0, 1]]
    roundtrip(project, {"op": "transform_component", "polygon": wall, "matrix": matrix})
    for pid, points in before.items():
        assert np.allclose(corners(project, pid), points + [2.0, -1.0, 0.5], atol=1e-6)
    assert project.closed
    with pytest.raises(EditError, match="singular"):
        project.apply({"op": "transform_component", "polygon": wall, "matrix": np.diag([1, 1, 0, 1]).tolist()})


def test_flip_a_window_onto_the_facade_plane(facade):
    project, wall, windows = facade
    plane = project.model.polygons[wall]["plane"]
    roundtrip(project, {"op": "flip_polygon", "polygon": windows[0], "plane": plane, "snap": False})
    assert project.model.polygons[windows[0]]["plane"] == plane
    assert np.abs(project.model.plane(plane).distance(corners(project, windows[0]))).max() < 1e-9


def test_set_label(facade):
    project, wall, _ = facade
    roundtrip(project, {"op": "set_label", "polygon": wall, "label": "door"})
    assert project.model.polygons[wall]["label"] == "door"
    with pytest.raises(EditError, match="must be one of"):
        project.apply({"op": "set_label", "polygon": wall, "label": "spaceship"})


def test_unlabelled_polygons_get_the_labels_an_export_would_give(facade):
    project, wall, windows = facade
    for pid, record in list(project.model.polygons.items()):
        project.apply({"op": "set_label", "polygon": pid, "label": ""})
    labels = project.model.to_json(project.closed)["labels"]
    assert sorted(labels.values()) == sorted(["ground"] + ["roof"] * 2 + ["wall"] * 6)  # loose windows: walls
    assert all(r["label"] == "" for r in project.model.polygons.values())            # nothing stored
    for window in windows:
        project.apply({"op": "connect", "child": window, "parent": wall})
    labels = project.model.to_json(project.closed)["labels"]
    assert [labels[str(w)] for w in windows] == ["window", "window"]
    assert {labels[str(p)] for p, r in project.model.polygons.items() if r["side_of"] is not None} == {"wall"}
    project.apply({"op": "set_label", "polygon": windows[0], "label": "door"})      # a given label wins
    assert project.model.to_json(project.closed)["labels"][str(windows[0])] == "door"


def test_delete_polygon(facade):
    project, wall, windows = facade
    project.apply({"op": "connect", "child": windows[0], "parent": wall})
    roundtrip(project, {"op": "delete_polygon", "polygon": windows[0]})
    assert not [p for p in project.model.polygons.values() if p["side_of"] == windows[0]]


@pytest.mark.parametrize("request_, status, message", [
    ({"op": "teleport"}, 422, "unknown operation"),
    ({"op": "move_vertex", "polygon": 999, "vertex": 0, "to": [0, 0]}, 404, "no polygon with id 999"),
    ({"op": "move_vertex", "polygon": 0, "vertex": 99, "to": [0, 0]}, 422, "out of range"),
    ({"op": "move_vertex", "polygon": 0, "vertex": 0, "to": [0, "x"]}, 422, "must be 2 numbers"),
    ({"op": "move_vertex", "polygon": 0, "vertex": 0}, 422, "to: is required"),
    ({"op": "move_vertex", "polygon": 0, "vertex": 0, "to": [1e300, 1e300], "ring": 5}, 422, "no ring 5"),
    ({"op": "sketch_polygon", "plane": 0, "points": [[0, 0], [1, 1], [2, 2]]}, 422, "without area"),
    ({"op": "sketch_polygon", "plane": 0, "points": [[0, 0], [3, 2], [3, 0], [0, 1]]}, 422, "self-intersecting"),
    ({"op": "sketch_polygon", "plane": 0, "points": [[0, 0], [1, 1]]}, 422, "at least 3"),
    ({"op": "sketch_polygon", "plane": 77, "points": [[0, 0], [1, 0], [0, 1]]}, 404, "no plane"),
    ({"op": "connect", "child": 0, "parent": 0}, 422, "its own parent"),
    ({"op": "select", "kind": "cloud", "id": 0}, 422, "must be plane"),
    ({"op": "split_segment", "segment": 0}, 404, "no segment"),
    ({"op": "transform_component", "polygon": 0, "matrix": [[1, 0], [0, 1]]}, 422, "4 x 4"),
    ({"op": "move_vertex", "polygon": 0, "vertex": 0, "to": [0, 0], "snap": "yes"}, 422, "true or false"),
])
def test_bad_edits_are_refused_and_leave_the_model_untouched(facade, request_, status, message):
    project, _, _ = facade
    before = project.model.canonical()
    with pytest.raises(EditError, match=message) as caught:
        project.apply(request_)
    assert caught.value.status == status
    assert project.model.canonical() == before
    assert project.history()["undo"] == []


def test_a_drag_that_folds_the_polygon_is_refused(facade):
    project, _, windows = facade
    outer = project.model.polygons[windows[0]]["outer"]
    before = project.model.canonical()
    with pytest.raises(EditError, match="self-intersecting"):
        project.apply({"op": "move_vertex", "polygon": windows[0], "vertex": 0,
                       "to": [2 * outer[2][0] - outer[0][0] + 5, outer[0][1]]})
    assert project.model.canonical() == before


def test_history_survives_reopening_and_undo_goes_on_from_there(tmp_path, facade):
    project, wall, windows = facade
    states = [project.model.canonical()]
    project.apply({"op": "connect", "child": windows[0], "parent": wall})
    states.append(project.model.canonical())
    project.apply({"op": "set_label", "polygon": wall, "label": "wall"})
    states.append(project.model.canonical())
    project.apply({"op": "move_polygon", "polygon": windows[1], "by": [0.1, 0.1]})
    states.append(project.model.canonical())
    project.undo()
    path = project.store.path
    project.close()
    reopened = Project.open(path)
    assert reopened.model.canonical() == states[2]
    assert [op["op"] for op in reopened.history()["undo"]] == ["connect", "set_label"]
    assert [op["op"] for op in reopened.history()["redo"]] == ["move_polygon"]
    reopened.redo()
    assert reopened.model.canonical() == states[3]
    reopened.undo(), reopened.undo(), reopened.undo()
    assert reopened.model.canonical() == states[0]
    with pytest.raises(EditError, match="nothing to undo") as caught:
        reopened.undo()
    assert caught.value.status == 409
    # a new edit after undoing drops the redo stack (kept in the file as discarded history)
    reopened.apply({"op": "set_label", "polygon": wall, "label": "roof"})
    assert reopened.history()["redo"] == []
    with pytest.raises(EditError, match="nothing to redo"):
        reopened.redo()
    actions = [entry["action"] for entry in reopened.log()]
    assert actions == ["create", "op", "op", "op", "undo", "redo", "undo", "undo", "undo", "op"]
    assert all(entry["seconds"] >= 0 and entry["at"] > 0 for entry in reopened.log())
    reopened.close()


def test_opening_what_is_not_a_project_names_the_file(tmp_path):
    bogus = tmp_path / "notes.snapwright"
    bogus.write_text("hello")
    with pytest.raises(SnapwrightError, match="notes.snapwright: is not a readable project"):
        Project.open(bogus)
    with pytest.raises(SnapwrightError, match="no such project file"):
        Project.open(tmp_path / "missing.snapwright")


@pytest.fixture(scope="module")
def scanned(tmp_path_factory):
    """A project from a scan of a facade (6 x 4 m) with a 1.2 m window pane 0.15 m behind it, the
    RANSAC tolerance wide enough to take pane and wall as one segment: the parallel structure of
    the thesis's Figure 5.2."""
    rng = np.random.default_rng(5)
    u, v = rng.uniform([0, 0], [6, 4], (12000, 2)).T
    pane = (u > 2.4) & (u < 3.6) & (v > 1.4) & (v < 2.6)
    points = np.column_stack([u, np.where(pane, 0.15, 0.0), v])
    normals = np.tile([0.0, -1.0, 0.0], (len(points), 1))
    path = tmp_path_factory.mktemp("scan") / "facade.snapwright"
    project = Project.create(path, PointCloud(points, normals), epsilon=0.3)
    # Snapwright's own RANSAC already keeps the pane apart (its parallel-structure test); other
    # segmenters do not: the file is given the one merged segment they would make
    assert len(project.model.segments) == 2
    labels = project.cloud()["labels"].copy()
    labels[labels == 1] = 0
    with project.store.transaction():
        project.store.put_array("labels", labels)
        project.store.put_record("segment", 1, None)
    project.close()
    return path


def test_split_segment_separates_parallel_structures(scanned, tmp_path):
    import shutil
    path = tmp_path / "copy.snapwright"
    shutil.copy(scanned, path)
    project = Project.open(path)
    labels = project.cloud()["labels"].copy()
    # the segment whose points spread furthest off its plane holds two parallel structures
    spread = {}
    for key, segment in project.model.segments.items():
        members = project.cloud()["points"][labels == key]
        spread[key] = np.ptp(members @ np.asarray(segment["normal"]) - segment["offset"])
    key = max(spread, key=spread.get)
    count = len(project.model.segments)
    result = roundtrip(project, {"op": "split_segment", "segment": key})
    assert len(project.model.segments) == count + 1
    new_key = max(project.model.segments)
    first, second = project.model.segments[key], project.model.segments[new_key]
    assert np.dot(first["normal"], second["normal"]) > 0.99
    assert abs(first["offset"] - second["offset"]) > 0.05          # the two planes lie apart
    after = project.cloud()["labels"]
    assert np.sum(after == new_key) == second["points"] > 0
    assert np.all(after[labels != key] == labels[labels != key])
    assert any(project.model.polygons[p]["segment"] == key for p in result["changed"]["polygon"]
               if p in project.model.polygons)
    project.undo()
    assert np.array_equal(project.cloud()["labels"], labels)
    project.close()
    assert np.array_equal(Project.open(path).cloud()["labels"], labels)


def test_a_change_of_sign_of_zero_is_recorded_and_undone():
    """Python's == says -0.0 == 0.0; the stored model and the undo record must not."""
    from snapwright.model.model import Change, Model
    model = Model()
    model.put("plane", 0, {"id": 0, "normal": [-1.0, 0.0, 0.0], "offset": 0.0, "segment": -1})
    before = model.canonical()
    change = Change(model)
    change.put("plane", 0, {"id": 0, "normal": [-1.0, -0.0, 0.0], "offset": 0.0, "segment": -1})
    diff = change.diff()
    assert len(diff["records"]) == 1 and change.changed("plane") == {0}
    from snapwright.model.model import apply_diff
    apply_diff(model, diff, forward=False)
    assert model.canonical() == before


def test_the_editor_outlines_a_segment_as_reconstruct_does(tmp_path):
    """Re-polygonizing (split_segment) takes its edges from the neighbouring planes as reconstruct
    does (recon.neighbour_corners): with the labels unchanged, every segment's outline is the
    reconstruction's, on a house where the neighbours' lines change some of them."""
    from snapwright.model import Plane
    from snapwright.recon.pipeline import reconstruct
    from snapwright.synth import ScanSettings, make_building, simulate_scan

    scan = simulate_scan(make_building("dormer", 0), ScanSettings(noise=0.005, scanners="all", seed=0))
    cloud = PointCloud(scan.points, scan.normals)
    reconstruction = reconstruct(cloud, snap=False)
    project = Project.from_reconstruction(tmp_path / "dormer.snapwright", cloud, reconstruction, {})
    context = project._context()
    labels = project.cloud()["labels"]
    segments = project.model.segments
    refitted = 0
    for key, record in segments.items():
        plane = Plane(np.asarray(record["normal"]), record["offset"])
        members = cloud.points[labels == key]
        made = context.polygonize(plane, members, key, labels, segments)
        expected = [p for p in reconstruction.polygons if p.segment == key]
        assert len(made) == len(expected)
        for mine, theirs in zip(made, expected):
            assert np.allclose(mine.exterior, theirs.exterior, atol=1e-9)
        alone = context.polygonize(plane, members, key, np.where(labels == key, key, -1), segments)
        refitted += any(len(a.exterior) != len(m.exterior) or not np.allclose(a.exterior, m.exterior)
                        for a, m in zip(alone, made))
    assert refitted >= 1
    project.close()


def test_the_mesh_of_a_photo_networks_house_has_no_collapsed_slivers(tmp_path):
    """The gable house from its photo network's sparse points (with occluders): the ground's points
    make a flat polygon at ground height; no wall is extruded under it (snap.extrude: it stands on
    the ground), so welding collapses no polygon's ring to an edge and the mesh draws them all."""
    from snapwright.io.networks import read_network
    from snapwright.synth.photos import PhotoSettings, synthesize_network

    synthesize_network("gable", PhotoSettings(photos=10, width=480, height=360, occluders=6), tmp_path / "net")
    network = read_network(tmp_path / "net")
    project = Project.create(tmp_path / "photos.snapwright", PointCloud(network.points.copy()))
    mesh = project.mesh()
    assert all(len(face) >= 3 for face in mesh.faces)
    drawn = {int(name.split("_")[1]) for name in mesh.objects}
    assert drawn == set(project.model.polygons)
    for pid in drawn:
        assert shapely.Polygon(project.model.polygons[pid]["outer"]).area > 1e-4
    project.close()


def test_a_sliver_welded_to_an_edge_is_left_out_of_the_mesh(tmp_path):
    """Adjacency that welds two corners of a triangle to one vertex (a project saved after an edit
    collapsed it) leaves the triangle no area: the mesh skips it and keeps the rest."""
    ground = Plane(np.array([0.0, 0.0, 1.0]), 0.0)
    square = PlanarPolygon(ground, np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]))
    sliver = PlanarPolygon(ground, np.array([[1.0, 0.0], [1.0, 0.001], [2.0, 0.0005]]))
    project = Project.from_polygons(tmp_path / "sliver.snapwright", [square, sliver], r_max=1e-6)
    try:
        first, second = sorted(project.model.polygons)
        # both of the sliver's corners at x = 1 welded to the square's corner (1, 0)
        project.model.state["adjacency"] = {"vv": [[second, 0, 0, first, 0, 1], [second, 0, 1, first, 0, 1]],
                                            "ve": [], "vf": []}
        mesh = project.mesh()
        assert mesh.objects == [f"polygon_{first}"]
        assert len(set(mesh.faces[0].tolist())) == 4
    finally:
        project.close()
