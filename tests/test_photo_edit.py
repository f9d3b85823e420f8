"""Modelling on photos in a project: the `sketch_on_shot` edit (single shot on the best segment's
plane or a given plane, multi-shot DLT), undo / redo, its refusals, the server's shot routes (with
the multi-shot guidance and the suggestions in further shots) and where a polygon is put in 3D to
be suggested elsewhere, on a project made from a synthetic photo network of a gable house
(320 x 240, 14 photos)."""

from __future__ import annotations

import shutil

import cv2
import numpy as np
import pytest
from fastapi.testclient import TestClient

from network_project import front_window, network_project
from snapwright.geometry import newell_normal
from snapwright.model.ops import EditError
from snapwright.model.project import Project
from snapwright.server.app import create_app


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    folder = tmp_path_factory.mktemp("photo-edit")
    path, truth = network_project(folder)
    return folder, path, truth


@pytest.fixture
def project(made, tmp_path):
    _, path, _ = made
    copy = tmp_path / "copy.snapwright"
    shutil.copy(path, copy)
    opened = Project.open(copy)
    yield opened
    opened.close()


@pytest.fixture
def window(made, project):
    return front_window(made[2], project)


def new_corners(project: Project, before: set) -> np.ndarray:
    added = [pid for pid in project.model.polygons if pid not in before]
    assert len(added) == 1
    return project.model.rings_3d(added[0])[0]


def worst(corners: np.ndarray, truth: np.ndarray) -> float:
    """The largest distance of a true corner from its nearest made corner."""
    assert len(corners) == len(truth)
    return float(np.linalg.norm(truth[:, None] - corners[None], axis=2).min(axis=1).max())


def test_single_shot_on_the_best_plane_within_half_a_percent_and_undone(project, window):
    before = set(project.model.polygons)
    state = project.model.canonical()
    result = project.apply({"op": "sketch_on_shot", "shot": window.shot, "points": window.pixels.tolist(),
                            "plane": "best", "label": "window"})
    assert result["op"] == "sketch_on_shot"
    corners = new_corners(project, before)
    assert worst(corners, window.corners) < 0.005 * window.diagonal
    added = [pid for pid in project.model.polygons if pid not in before][0]
    assert project.model.polygons[added]["label"] == "window"
    assert project.model.polygons[added]["segment"] >= 0
    project.undo()
    assert project.model.canonical() == state
    project.redo()
    assert worst(new_corners(project, before), window.corners) < 0.005 * window.diagonal


def test_on_a_given_plane_and_from_three_shots(project, window):
    photos = project.photos()
    # a plane of the model through the window: that of the best segment
    cloud = project.segment_cloud()
    ranked, verdict, _ = photos.candidates(window.shot, window.pixels, cloud)
    assert verdict.colour == "green"
    plane = next(p for p, r in project.model.planes.items() if r["segment"] == ranked[0]["segment"])
    before = set(project.model.polygons)
    project.apply({"op": "sketch_on_shot", "shot": window.shot, "points": window.pixels.tolist(), "plane": plane,
                   "snap": False})
    assert worst(new_corners(project, before), window.corners) < 0.005 * window.diagonal
    project.undo()
    # the same window seen by two further shots, exact projections: DLT
    others = []
    for sid, shot in photos.shots.items():
        pixels, depth = shot.project(window.corners)
        inside = np.all((pixels > 2) & (pixels < [shot.camera.width - 2, shot.camera.height - 2]))
        if sid != window.shot and np.all(depth > 0) and inside and shot.direction @ [0, 1, 0] > 0.3:
            others.append({"shot": sid, "points": pixels.tolist()})
    assert len(others) >= 2
    project.apply({"op": "sketch_on_shot", "shot": window.shot, "points": window.pixels.tolist(),
                   "views": others[:2], "snap": False})
    assert worst(new_corners(project, before), window.corners) < 0.005 * window.diagonal


def test_refusals_name_the_argument(project, window):
    pixels = window.pixels.tolist()
    cases = [
        ({"shot": window.shot, "points": pixels[:2], "plane": "best"}, "points", "at least 3"),
        ({"shot": 999, "points": pixels, "plane": "best"}, "shot", "no shot with id 999"),
        ({"shot": window.shot, "points": pixels}, "plane", "views"),
        ({"shot": window.shot, "points": [[1, 1], [40, 1], [40, 20]], "plane": "best"}, "plane", "no plane found"),
        ({"shot": window.shot, "points": pixels, "views": [{"shot": window.shot, "points": pixels[:3]}]},
         "views[0]", "corners"),
        ({"shot": window.shot, "points": "corners", "plane": "best"}, "points", "pixels"),
    ]
    state = project.model.canonical()
    for args, argument, words in cases:
        with pytest.raises(EditError) as caught:
            project.apply({"op": "sketch_on_shot", **args})
        assert caught.value.source == argument and words in caught.value.reason, (args, str(caught.value))
    # a plane the rays meet behind the camera (the plane of the facade seen from the back)
    shot = project.photos().shots[window.shot]
    behind = {"id": 0, "normal": shot.direction.tolist(), "offset": float(shot.direction @ shot.center - 5.0)}
    from snapwright.model.model import Change
    change = Change(project.model)
    change.put("plane", 10_000, {**behind, "id": 10_000, "segment": -1})
    with pytest.raises(EditError, match="behind the camera"):
        project.apply({"op": "sketch_on_shot", "shot": window.shot, "points": pixels, "plane": 10_000})
    change.rollback()
    assert project.model.canonical() == state


def test_no_network_no_photo_edit(tmp_path, cube):
    from snapwright.model import polygons_from_mesh
    plain = Project.from_polygons(tmp_path / "plain.snapwright", polygons_from_mesh(cube))
    with pytest.raises(EditError, match="no photo network"):
        plain.apply({"op": "sketch_on_shot", "shot": 1, "points": [[0, 0], [1, 0], [1, 1]], "plane": "best"})
    client = TestClient(create_app(tmp_path / "plain.snapwright"))
    assert client.get("/api/shots").json() == {"shots": []}
    assert client.get("/api/shots/1/camera").status_code == 404
    plain.close()


def test_shot_routes(project, window, made):
    client = TestClient(create_app(project.store.path))
    shots = client.get("/api/shots").json()["shots"]
    assert len(shots) == 14 and all(s["image"] and s["width"] == 320 and s["height"] == 240 for s in shots)
    listed = next(s for s in shots if s["id"] == window.shot)
    assert listed["neighbours"] and window.shot not in listed["neighbours"]

    image = client.get(f"/api/shots/{window.shot}/image?max_side=160")
    assert image.status_code == 200 and image.headers["content-type"] == "image/jpeg"
    decoded = cv2.imdecode(np.frombuffer(image.content, np.uint8), cv2.IMREAD_COLOR)
    assert decoded.shape == (120, 160, 3)
    assert client.get(f"/api/shots/{window.shot}/image?max_side=3").status_code == 422

    # the three.js camera: world -> view (inverse of matrix_world) -> projection -> NDC -> pixels
    camera = client.get(f"/api/shots/{window.shot}/camera?near=0.1&far=500").json()
    world = np.linalg.inv(np.array(camera["matrix_world"]))
    clip = (np.array(camera["projection"]) @ world @ np.column_stack([window.corners, np.ones(4)]).T).T
    ndc = clip[:, :3] / clip[:, 3:]
    pixels = np.column_stack([(ndc[:, 0] + 1) / 2 * camera["width"], (1 - ndc[:, 1]) / 2 * camera["height"]])
    assert np.abs(pixels - window.pixels).max() < 1e-6
    assert np.all((ndc[:, 2] > -1) & (ndc[:, 2] < 1))
    assert client.get(f"/api/shots/{window.shot}/camera?near=5&far=1").json()["detail"].startswith("far:")

    lines = client.get(f"/api/shots/{window.shot}/segments").json()["segments"]
    assert len(lines) > 20 and len(lines[0]) == 5

    rng = np.random.default_rng(3)
    sketch = window.pixels + rng.uniform(-3, 3, (4, 2))
    snapped = client.post(f"/api/shots/{window.shot}/snap", json={"points": sketch.tolist()}).json()
    assert all(snapped["snapped"]) and np.abs(np.array(snapped["corners"]) - window.pixels).max() < 4.0
    planes = client.post(f"/api/shots/{window.shot}/planes", json={"points": snapped["corners"]}).json()
    assert planes["guidance"]["colour"] == "green" and planes["candidates"][0]["h"] > 0
    assert planes["candidates"][0]["plane"] in {p["id"] for p in client.get("/api/model").json()["planes"]}

    bad = client.post(f"/api/shots/{window.shot}/snap", json={"points": [[1, 2], [3, 4]]})
    assert bad.status_code == 422 and bad.json()["detail"].startswith("points:")
    assert client.post(f"/api/shots/{window.shot}/snap", json={"points": [["a", 1]] * 3}).status_code == 422
    assert client.get("/api/shots/999/segments").json()["detail"] == "shot: no shot with id 999"

    # the photo file gone: a clear 404 (what the server knows of it is its stored path)
    folder = made[0] / "net" / "images"
    name = project.photos().shots[window.shot].image.name
    moved = folder / f"{name}.away"
    (folder / name).rename(moved)
    try:
        missing = client.get(f"/api/shots/{window.shot}/image?max_side=100")
        assert missing.status_code == 404 and name in missing.json()["detail"]
    finally:
        moved.rename(folder / name)


def sightings(project: Project, ring: np.ndarray, margin: float = 4.0) -> dict[int, np.ndarray]:
    """The shots that see ``ring`` whole and from its front: their pixels of it."""
    normal = newell_normal(ring)
    out = {}
    for sid, shot in project.photos().shots.items():
        pixels, depth = shot.project(ring)
        inside = np.all((pixels > margin) & (pixels < [shot.camera.width - margin, shot.camera.height - margin]))
        towards = shot.center - ring.mean(axis=0)
        if np.all(depth > 0) and inside and normal @ towards > 0.3 * np.linalg.norm(towards):
            out[sid] = pixels
    return out


def test_multi_shot_guidance_and_suggestion_routes(project, window):
    """POST /api/shots/{id}/planes with further views: red in one shot (no segment passes a high
    threshold), yellow in two, green in three, with the DLT corners; green on an existing polygon's
    plane; POST /api/shots/{id}/suggest:
    the window's placement in further shots, from its segment's plane or from two placements, the
    top suggestion on the window."""
    client = TestClient(create_app(project.store.path))
    seen = sightings(project, window.corners)
    others = [sid for sid in seen if sid != window.shot]
    assert len(others) >= 2
    first = {"points": window.pixels.tolist(), "threshold": 0.99}
    views = [{"shot": sid, "points": seen[sid].tolist()} for sid in others[:2]]
    colours = []
    for count in range(3):
        reply = client.post(f"/api/shots/{window.shot}/planes", json={**first, "views": views[:count]}).json()
        colours.append(reply["guidance"]["colour"])
        assert reply["shots"] == count + 1
    assert colours == ["red", "yellow", "green"]
    corners = np.array(reply["triangulated"]["corners"])
    assert worst(corners, window.corners) < 0.005 * window.diagonal and reply["triangulated"]["residual_px"] < 0.5
    # on an existing polygon's plane (6.4.3): green in one shot
    plane = next(iter(project.model.planes))
    reply = client.post(f"/api/shots/{window.shot}/planes", json={**first, "plane": plane}).json()
    assert reply["guidance"]["colour"] == "green" and "existing polygon" in reply["guidance"]["reason"]
    missing = client.post(f"/api/shots/{window.shot}/planes", json={**first, "plane": 10_000})
    assert missing.status_code == 404 and missing.json()["detail"] == "plane: no plane with id 10000"

    # suggestions between the two other shots, which see the window about as large (colour bands of
    # alike widths): on the best segment's plane from one placement, then by DLT from two; the
    # projection of the provisional corners and the top suggestion land on the window, and the
    # suggestions are the workspace's
    planes = client.post(f"/api/shots/{window.shot}/planes", json={"points": window.pixels.tolist()}).json()
    segment = planes["candidates"][0]["segment"]
    record = project.model.segments[segment]
    source, target = sorted(others[:2], key=lambda sid: -np.ptp(seen[sid][:, 0]))
    placed = [{"shot": source, "points": seen[source].tolist()}]
    photos, cloud = project.photos(), project.segment_cloud()
    for body in ({"views": placed, "segment": segment},
                 {"views": placed + [{"shot": window.shot, "points": first["points"]}]}):
        reply = client.post(f"/api/shots/{target}/suggest", json=body).json()
        assert np.hypot(*(np.array(reply["projection"]) - seen[target]).T).max() < 0.5
        assert reply["suggestions"], body
        top = np.array(reply["suggestions"][0]["corners"])
        assert np.hypot(*(top - seen[target]).T).max() < 3.0
        plane = np.array([*record["normal"], record["offset"]]) if "segment" in body else None
        expected, _ = photos.suggest(target, [(v["shot"], np.array(v["points"])) for v in body["views"]], plane, cloud)
        assert [s["corners"] for s in reply["suggestions"]] == [e.corners.tolist() for e in expected]
        scores = [s["score"] for s in reply["suggestions"]]
        assert scores == sorted(scores, reverse=True)

    at_window = [{"shot": window.shot, "points": window.pixels.tolist()}]
    bad = [(999, {"views": at_window}, 404, "shot: no shot with id 999"),
           (others[0], {"views": []}, 422, "views: give the polygon"),
           (others[0], {"views": [{"shot": others[0], "points": window.pixels.tolist()}]}, 422, "already placed"),
           (others[0], {"views": at_window + [{"shot": others[1], "points": window.pixels[:3].tolist()}]}, 422,
            "views[1].points: has 3 corners"),
           (others[0], {"views": at_window + [{"shot": 999, "points": window.pixels.tolist()}]}, 422,
            "views[1].shot: no shot with id 999"),
           (others[0], {"views": [{"shot": window.shot, "points": "corners"}]}, 422, "views[0].points"),
           (others[0], {"views": [{"points": window.pixels.tolist()}]}, 422, "views[0]: give"),
           (others[0], {"views": at_window, "plane": 10_000}, 404, "plane: no plane with id 10000"),
           (others[0], {"views": at_window, "segment": 10_000}, 404, "segment: no segment with id 10000")]
    for target, body, status, words in bad:
        reply = client.post(f"/api/shots/{target}/suggest", json=body)
        assert reply.status_code == status and words in reply.json()["detail"], (body, reply.json())
    reply = client.post(f"/api/shots/{window.shot}/planes", json={"points": window.pixels.tolist(), "views": at_window})
    assert reply.status_code == 422 and reply.json()["detail"] == f"views[0].shot: shot {window.shot} is given twice"


def test_provisional_corners_for_suggestions(project, window):
    """Where a polygon is put in 3D to be projected into further shots: on a given plane; by DLT
    from two placements; without either, on the plane of the segment around it in the cloud (the
    window's wall), or without a cloud on a plane facing the shot at the depth of the near points
    around it."""
    from snapwright.errors import SnapwrightError
    from snapwright.photo.workspace import surrounding_plane

    photos, cloud = project.photos(), project.segment_cloud()
    shot = photos.shots[window.shot]
    placed = [(window.shot, window.pixels)]
    wall = np.array([0.0, -1.0, 0.0, 0.0])
    corners, on_plane = photos.provisional(placed, wall)
    assert on_plane and np.abs(corners @ wall[:3] - wall[3]).max() < 1e-9
    other = next(sid for sid, pixels in sightings(project, window.corners).items() if sid != window.shot)
    corners, on_plane = photos.provisional(placed + [(other, photos.shots[other].project(window.corners)[0])])
    assert on_plane and worst(corners, window.corners) < 0.005 * window.diagonal

    around = surrounding_plane(shot, window.pixels, cloud[0])
    assert around is not None and around[:3] @ shot.center - around[3] > 0        # it faces the shot
    corners, on_plane = photos.provisional(placed, cloud=cloud)
    assert on_plane and np.abs(corners @ around[:3] - around[3]).max() < 1e-9
    assert worst(corners, window.corners) < 0.01 * window.diagonal                 # the wall, or the pane

    corners, on_plane = photos.provisional(placed)
    depths = (corners - shot.center) @ shot.direction
    assert not on_plane and np.ptp(depths) < 1e-9
    true_depth = float(np.mean((window.corners - shot.center) @ shot.direction))
    assert abs(depths[0] - true_depth) < 0.25 * true_depth

    with pytest.raises(SnapwrightError, match="no shot with id 999") as caught:
        photos.provisional([(999, window.pixels)])
    assert caught.value.source == "views[0].shot"
