"""Synthetic photo networks: photos, cameras and sparse points that agree with the truth exactly."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import shapely

from snapwright.geometry import newell_normal, plane_frame
from snapwright.io.networks import read_network
from snapwright.photo.network import Shot
from snapwright.synth.photos import PhotoSettings, make_camera, synthesize_network
from snapwright.synth.render import Lighting, render
from tests.command_line import snapwright

SETTINGS = PhotoSettings(photos=8, width=320, height=240, seed=3)


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    folder = tmp_path_factory.mktemp("network")
    return folder, synthesize_network("gable", SETTINGS, folder)


def test_written_network_reads_back_with_subpixel_reprojection(made):
    folder, result = made
    network = read_network(folder)
    assert len(network.shots) == SETTINGS.photos and len(network.points) == len(result.network.points) > 1000
    errors = network.reprojection_errors()
    assert errors.mean() < 0.5 and np.median(errors) < 0.5
    assert all(len(seen) >= 2 for seen in network.observations)
    camera = next(iter(network.shots.values())).camera
    assert camera.model == "OPENCV" and (camera.width, camera.height) == (320, 240)
    for shot_id, shot in network.shots.items():
        original = result.network.shots[shot_id]
        assert np.allclose(shot.R, original.R, atol=1e-9) and np.allclose(shot.t, original.t, atol=1e-9)
        image = cv2.imread(str(shot.image))
        assert image is not None and image.shape == (240, 320, 3)
    summary = json.loads((folder / "synth.json").read_text())
    assert summary["points"] == len(network.points) and len(summary["lighting"]) == SETTINGS.photos


def test_points_lie_on_the_truth_surfaces(made):
    _, result = made
    scene, truth = result.scene, result.truth
    points, faces = result.network.points, result.point_faces
    on_building = 0
    for point, face in zip(points, faces):
        k = scene.truth_face[face]
        if k < 0:                                     # the ground around the building
            assert abs(point[2]) < 1e-9
            continue
        ring = truth.face_points(k)
        normal = newell_normal(ring)
        assert abs(normal @ (point - ring[0])) < 1e-6         # the truth is planar to its 1 µm grid
        u, v = plane_frame(normal)
        polygon = shapely.Polygon(np.column_stack([ring @ u, ring @ v]))
        assert polygon.buffer(1e-6).contains(shapely.Point(point @ u, point @ v))
        on_building += 1
    assert on_building > 0.8 * len(points)


def test_plaster_walls_have_holes_where_brick_and_windows_have_points(made):
    _, result = made
    scene = result.scene
    area: dict[str, float] = {}
    for face, ring in enumerate(scene.rings):
        if scene.truth_face[face] >= 0:
            material = scene.textures[scene.texture_of[face]].material
            area[material] = area.get(material, 0.0) + shapely.Polygon(
                np.column_stack([ring @ v for v in plane_frame(scene.normals[face])])).area
    counts = {m: result.point_materials.count(m) for m in area}
    density = {m: counts[m] / area[m] for m in area}
    assert area["plaster"] > 20 and area["brick"] > 20
    assert density["brick"] > 10 and density["window"] > 1
    assert density["plaster"] < 0.05 * min(density["brick"], density["window"])


def _visible_windows(result, shot, render_result, minimum=600):
    scene = result.scene
    for face in range(len(scene.rings)):
        if scene.labels[face] == "window" and (render_result.face == face).sum() >= minimum:
            yield face


def test_projected_window_edges_and_corners_land_on_the_rendered_edges(made):
    _, result = made
    scene = result.scene
    camera = make_camera(PhotoSettings(width=640, height=480))     # the same views, frames 5 px wide
    checked_edges = checked_corners = 0
    for original in result.network.shots.values():
        shot = Shot(original.id, original.name, camera, original.R, original.t)
        rendered = render(scene, shot, Lighting())
        luminance = cv2.cvtColor(rendered.albedo, cv2.COLOR_RGB2GRAY)
        for face in _visible_windows(result, shot, rendered):
            texture = scene.textures[scene.texture_of[face]]
            lo, hi = texture.uv(scene.rings[face]).min(axis=0), texture.uv(scene.rings[face]).max(axis=0)
            u, v = lo[0] + 0.25 * (hi[0] - lo[0]), lo[1] + 0.25 * (hi[1] - lo[1])
            # the glass's edges behind the 7 cm frame: albedo steps, (point, a point 5 cm into the glass)
            for edge, inward in ((lo[0] + 0.07, v), (0.05, 0)), ((hi[0] - 0.07, v), (-0.05, 0)), \
                                ((u, lo[1] + 0.07), (0, 0.05)):
                (p, q), _ = shot.project(texture.point(np.array([edge, np.add(edge, inward)])))
                direction = (q - p) / np.linalg.norm(q - p)
                steps = np.arange(-3, 3.01, 0.05)
                line = p + steps[:, None] * direction - 0.5         # pixel centres at integers for cv2.remap
                profile = cv2.remap(luminance, line[:, :1].astype(np.float32), line[:, 1:].astype(np.float32),
                                    cv2.INTER_LINEAR).ravel()
                ends = [rendered.face[int(y), int(x)] for x, y in (p - 3.5 * direction, p + 3.5 * direction)]
                if ends != [face, face] or np.ptp(profile) < 0.2:  # hidden behind the reveal, or too small
                    continue
                offset = steps[np.argmax(np.abs(np.gradient(profile)))]
                assert abs(offset) <= 1.0, (shot.name, face, edge, offset)
                checked_edges += 1
            # the pane's corners: where the renderer's face map changes, within a pixel
            corners, _ = shot.project(scene.rings[face])
            for (x, y), corner in zip(corners, scene.rings[face]):
                if not (2 <= x < shot.camera.width - 2 and 2 <= y < shot.camera.height - 2):
                    continue
                ray = (corner - shot.center) / np.linalg.norm(corner - shot.center)
                _, hit = scene.cast(shot.center[None], ray[None])
                if hit[0] < np.linalg.norm(corner - shot.center) - 1e-3:
                    continue                                  # the reveal hides this corner
                around = rendered.face[int(y) - 1:int(y) + 2, int(x) - 1:int(x) + 2]
                assert (around == face).any() and (around != face).any(), (shot.name, face, x, y)
                checked_corners += 1
    assert checked_edges >= 8 and checked_corners >= 8, (checked_edges, checked_corners)


def test_renders_and_points_are_deterministic_for_a_seed():
    small = PhotoSettings(photos=16, width=240, height=180, seed=5, max_points=300)
    first, second = synthesize_network("hip", small), synthesize_network("hip", small)
    assert np.array_equal(first.network.points, second.network.points)
    assert first.network.observations == second.network.observations
    shot = first.network.shots[1]
    a = render(first.scene, shot, first.lighting[1]).image
    b = render(second.scene, second.network.shots[1], second.lighting[1]).image
    assert np.array_equal(a, b)
    other = synthesize_network("hip", PhotoSettings(photos=16, width=240, height=180, seed=6, max_points=300))
    assert not np.array_equal(other.network.shots[1].R, shot.R)


def test_exposure_scales_the_photo(made):
    _, result = made
    shot = result.network.shots[2]
    plain = render(result.scene, shot, Lighting(exposure=1.0)).image.astype(float)
    brighter = render(result.scene, shot, Lighting(exposure=1.25)).image.astype(float)
    usable = (plain > 20) & (plain < 180)
    assert abs(np.median(brighter[usable] / plain[usable]) - 1.25) < 0.02


def test_cli_writes_a_colmap_network_with_truth(tmp_path):
    out = tmp_path / "net"
    made = snapwright("synth", "hip", "--photos", "16", "-o", str(out), "--truth", str(tmp_path / "truth.obj"),
                      "--width", "240", "--height", "180", "--seed", "2", "--no-distortion")
    assert made.returncode == 0, made.stderr
    assert sorted(p.name for p in (out / "images").iterdir()) == [f"IMG_{k:04d}.jpg" for k in range(1, 17)]
    assert sorted(p.name for p in (out / "sparse").iterdir()) == ["cameras.txt", "images.txt", "points3D.txt"]
    assert (tmp_path / "truth.obj").stat().st_size > 0
    assert json.loads((out / "synth.json").read_text())["camera"]["model"] == "PINHOLE"
    network = read_network(out)
    assert len(network.shots) == 16 and len(network.points) > 100


@pytest.mark.parametrize("args, message", [
    (["synth", "gable", "--photos", "-3", "-o", "net"], "--photos: must be between 2"),
    (["synth", "castle", "--photos", "4", "-o", "net"], "castle: unknown building type"),
    (["synth", "castle", "-o", "scan.ply"], "castle: unknown building type"),
    (["synth", "gable", "--photos", "4", "--width", "0", "-o", "net"], "--width: must be between"),
    (["synth", "gable", "--width", "640", "-o", "scan.ply"], "--width: applies to photos only"),
])
def test_cli_refuses_bad_photo_arguments_in_one_line(tmp_path, args, message):
    result = snapwright(*args, cwd=tmp_path)
    assert result.returncode == 2 and message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
