"""Sketches lifted to 3D (thesis 6.4): single-shot scoring h = m r / n and ray-plane lifting,
multi-shot DLT with the 10-degree plane adjustment, and the guidance colours of 6.5.3."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from photo_scene import (DIAGONAL, WALL_PLANE, front_shot, perturbed, render, sample_plane, wall_cloud,
                         window_corners)
from snapwright.errors import SnapwrightError
from snapwright.model import Plane
from snapwright.photo.guidance import guidance
from snapwright.photo.lines import detect_segments
from snapwright.photo.network import Camera, Shot
from snapwright.photo.single_shot import (lift_to_plane, prepare_segment_cloud, score_segments,
                                          single_shot_polygon)
from snapwright.photo.sketch import snap_sketch
from snapwright.photo.triangulate import triangulate_points, triangulate_polygon

WALL = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 0.0, 6.0], [0.0, 0.0, 6.0]])


def _snapped(shot: Shot, corners3d: np.ndarray, seed: int) -> np.ndarray:
    """The window sketched 10 px off on a render of ``shot`` and snapped to its LSD segments."""
    image = render(shot)
    truth, _ = shot.project(corners3d)
    result = snap_sketch(perturbed(truth, 10.0, seed), detect_segments(image), image.shape[::-1])
    assert result.snapped.all()
    return result.corners


@pytest.fixture(scope="module")
def cloud():
    c = wall_cloud()
    return prepare_segment_cloud(c.points, c.labels, c.planes)


def test_single_shot_corners_within_half_a_percent(cloud):
    shot = front_shot()
    sketch = _snapped(shot, window_corners(0), seed=3)
    result = single_shot_polygon(shot, sketch, cloud)
    assert result.segment == 0                                 # the wall, not the ground or the side wall
    error = np.linalg.norm(result.corners - window_corners(0), axis=1).max() / DIAGONAL
    assert error < 0.005, error
    assert guidance(scores=result.scores).colour == "green"


def test_scores_follow_the_heuristic(cloud):
    shot = front_shot()
    wall_px, _ = shot.project(WALL)
    scores = score_segments(shot, wall_px, cloud)
    # the wall: almost every point inside; random (Poisson) points with splats of radius equal to the
    # mean nearest-neighbour distance q cover 1 - exp(-pi q^2 density) ~ 0.54 of the polygon
    assert scores.m[0] >= 0.99 * scores.n[0] and 0.45 < scores.r[0] < 0.7
    assert np.isclose(scores.h[0], scores.m[0] * scores.r[0] / scores.n[0])
    assert scores.h[1] < 0.01 and scores.h[2] < 0.01           # the ground and the side wall are beside it
    assert scores.best == 0 and scores.candidates.tolist()[0] == 0
    # a regular grid of spacing q is covered completely
    grid = np.stack(np.meshgrid(np.arange(0.025, 10, 0.05), np.arange(0.025, 6, 0.05)), -1).reshape(-1, 2)
    points = np.column_stack([grid[:, 0], np.zeros(len(grid)), grid[:, 1]])
    full = score_segments(shot, wall_px, (points, np.zeros(len(points), int), [WALL_PLANE]))
    assert full.r[0] > 0.93
    # a hole over the right half halves the fill ratio
    rng = np.random.default_rng(5)
    half = sample_plane([0, 0, 0], [1, 0, 0], [0, 0, 1], 10, 6, 6000, rng, 0.0, [0, 1, 0], hole=(5, 0, 10, 6))
    holed = score_segments(shot, wall_px, (half, np.zeros(len(half), int), [WALL_PLANE]))
    assert abs(holed.r[0] - 0.5 * scores.r[0]) < 0.06
    # points behind the camera never count
    behind = points.copy()
    behind[:, 1] = -30.0
    assert score_segments(shot, wall_px, (behind, np.zeros(len(behind), int), [WALL_PLANE])).m[0] == 0


def test_hidden_and_back_facing_segments_do_not_count():
    shot = front_shot()
    wall_px, _ = shot.project(WALL)
    rng = np.random.default_rng(8)
    front = sample_plane([0, 0, 0], [1, 0, 0], [0, 0, 1], 10, 6, 6000, rng, 0.0, [0, 1, 0])
    behind = sample_plane([-5, 4, -3], [1, 0, 0], [0, 0, 1], 20, 12, 6000, rng, 0.0, [0, 1, 0])
    points = np.concatenate([front, behind])
    labels = np.repeat([0, 1], 6000)
    planes = [WALL_PLANE, [0.0, -1.0, 0.0, -4.0]]             # both facing the camera; y = 0 and y = 4
    hidden = score_segments(shot, wall_px, (points, labels, planes))
    assert hidden.best == 0 and hidden.m[1] < 0.05 * hidden.m[0]   # the wall hides what is behind it
    seen_through = score_segments(shot, wall_px, (points, labels, planes), occlusion=False)
    assert seen_through.m[1] > 0.3 * hidden.m[0]               # the thesis' plain count sees it
    back = score_segments(shot, wall_px, (front, np.zeros(6000, int), [[0.0, 1.0, 0.0, 0.0]]))
    assert back.best is None                                   # a wall turning its back on the camera
    assert score_segments(shot, wall_px, (front, np.zeros(6000, int), [[0.0, 1.0, 0.0, 0.0]]),
                          facing=False).best == 0


def test_threshold_and_equal_candidates(cloud):
    shot = front_shot()
    window_px, _ = shot.project(window_corners(0))
    scores = score_segments(shot, window_px, cloud, threshold=0.5)
    assert scores.best is None                                 # the window covers a few % of the wall
    assert guidance(scores=scores).colour == "red"
    with pytest.raises(SnapwrightError, match="threshold"):
        single_shot_polygon(shot, window_px, cloud, threshold=0.5)
    # two equally good planes under the sketch: the facade steps 30 cm forward half way along
    rng = np.random.default_rng(2)
    left = sample_plane([0, 0, 0], [1, 0, 0], [0, 0, 1], 5, 6, 3000, rng, 0.0, [0, 1, 0])
    right = sample_plane([5, -0.3, 0], [1, 0, 0], [0, 0, 1], 5, 6, 3000, rng, 0.0, [0, 1, 0])
    points = np.concatenate([left, right])
    labels = np.repeat([0, 1], len(left))
    wall_px, _ = shot.project(WALL)
    twin = score_segments(shot, wall_px, (points, labels, [WALL_PLANE, [0, -1, 0, 0.3]]))
    assert len(twin.candidates) == 2 and guidance(scores=twin).colour == "yellow"


def test_lifting_undoes_the_projection_through_distortion():
    camera = Camera(2, "SIMPLE_RADIAL", 1280, 960, (1100.0, 640.0, 480.0, -0.08))
    shot = front_shot(camera=camera)
    pixels, _ = shot.project(window_corners(0))
    assert np.allclose(lift_to_plane(shot, pixels, WALL_PLANE), window_corners(0), atol=1e-6)
    plane = Plane(np.array([0.0, -1.0, 0.0]), 0.0)            # the plane of an existing polygon
    result = single_shot_polygon(shot, pixels, plane=plane)
    assert result.segment is None and np.allclose(result.corners, window_corners(0), atol=1e-6)
    assert guidance(existing_plane=True).colour == "green"
    with pytest.raises(SnapwrightError, match="behind the camera"):
        lift_to_plane(shot, pixels, [0.0, 1.0, 0.0, -20.0])   # y = -20: behind the camera at y = -12
    with pytest.raises(SnapwrightError, match="outside"):
        single_shot_polygon(shot, pixels + 5000.0, plane=plane)


def test_three_shot_dlt_where_the_cloud_has_no_points():
    shots = [front_shot(dx, shot_id=i) for i, dx in enumerate((-4.0, 0.0, 4.0))]
    truth = window_corners(1)
    sketches = [_snapped(shot, truth, seed=10 + i) for i, shot in enumerate(shots)]
    empty = wall_cloud(with_wall=False)                         # a uniform wall: no points on it
    assert score_segments(shots[1], sketches[1], (empty.points, empty.labels, empty.planes)).best is None
    assert guidance(shots=1, scores=score_segments(shots[1], sketches[1],
                                                   (empty.points, empty.labels, empty.planes))).colour == "red"
    result = triangulate_polygon(shots, sketches)
    error = np.linalg.norm(result.corners - truth, axis=1).max() / DIAGONAL
    assert error < 0.005, error
    assert result.residuals.shape == (3, 4) and result.residuals.max() < 1.0
    assert not result.adjusted and result.angle is None
    assert guidance(shots=3).colour == "green"
    two = triangulate_polygon(shots[:2], sketches[:2])
    assert np.linalg.norm(two.corners - truth, axis=1).max() / DIAGONAL < 0.005
    assert guidance(shots=2).colour == "yellow"


def test_candidate_plane_adopted_within_ten_degrees():
    shots = [front_shot(dx, shot_id=i) for i, dx in enumerate((-4.0, 0.0, 4.0))]
    truth = window_corners(0)
    sketches = [shot.project(truth)[0] + np.random.default_rng(i).normal(0, 0.5, (4, 2))
                for i, shot in enumerate(shots)]
    exact = triangulate_polygon(shots, sketches, WALL_PLANE)
    assert exact.adjusted and exact.angle < 1.0
    assert np.allclose(exact.corners @ WALL_PLANE[:3], WALL_PLANE[3], atol=1e-9)     # on the candidate
    assert np.linalg.norm(exact.corners - truth, axis=1).max() < np.linalg.norm(exact.triangulated - truth, axis=1).max() + 0.01
    projected = triangulate_polygon(shots, sketches, WALL_PLANE, relift=False)
    assert projected.adjusted and np.allclose(projected.corners @ WALL_PLANE[:3], 0.0, atol=1e-9)
    for degrees, adopted in ((8.0, True), (15.0, False)):
        a = np.radians(degrees)
        tilted = np.array([0.0, -np.cos(a), np.sin(a), 0.0])
        result = triangulate_polygon(shots, sketches, tilted)
        assert result.adjusted is adopted and abs(result.angle - degrees) < 1.0
        plane = tilted if adopted else result.fitted
        assert np.allclose(result.corners @ plane[:3], plane[3], atol=1e-9)


def test_dlt_is_exact_through_lens_distortion_and_refuses_degenerate_views():
    camera = Camera(3, "OPENCV", 1280, 960, (1100.0, 1090.0, 640.0, 480.0, -0.1, 0.02, 0.001, -0.001))
    shots = [front_shot(dx, camera=camera, shot_id=i) for i, dx in enumerate((-3.0, 0.5, 3.0))]
    truth = window_corners(0)
    pixels = [shot.project(truth)[0] for shot in shots]
    assert np.allclose(triangulate_points(shots, pixels), truth, atol=1e-6)
    with pytest.raises(SnapwrightError, match="at least 2"):
        triangulate_points(shots[:1], pixels[:1])
    same = Shot(9, "same", camera, shots[0].R, shots[0].t)
    with pytest.raises(SnapwrightError, match="centre"):
        triangulate_points([shots[0], same], [pixels[0], pixels[0]])
    near = front_shot(-2.999, camera=camera, shot_id=7)          # 1 mm from the first: no baseline
    with pytest.raises(SnapwrightError, match="degenerate views"):
        triangulate_points([shots[0], near], [pixels[0], near.project(truth)[0]])
    with pytest.raises(SnapwrightError, match="same 4 corners"):
        triangulate_points(shots[:2], [pixels[0], pixels[1][:3]])
    with pytest.raises(SnapwrightError, match="at least 3"):
        triangulate_polygon(shots[:2], [pixels[0][:2], pixels[1][:2]])


def test_guidance_rules():
    assert guidance(shots=1).colour == "red"
    assert guidance(shots=1, scores=[0.01, 0.0], threshold=0.02).colour == "red"
    assert guidance(shots=1, scores=[0.4, 0.1], threshold=0.02).colour == "green"
    assert guidance(shots=1, scores=[0.4, 0.38], threshold=0.02).colour == "yellow"
    assert guidance(shots=1, scores=[0.4, 0.38], threshold=0.39).colour == "green"    # only one accepted
    assert guidance(shots=2).colour == "yellow"
    assert guidance(shots=2, scores=[0.5, 0.49]).colour == "yellow"
    assert guidance(shots=3, scores=[0.5, 0.49]).colour == "green"
    assert guidance(shots=4).colour == "green"
    assert guidance(existing_plane=True).colour == "green"
    assert "two shots" in guidance(shots=2).reason and "threshold" in guidance().reason
    with pytest.raises(SnapwrightError):
        guidance(shots=0)


def test_suggestions_find_the_window_in_neighbouring_shots():
    from snapwright.photo.suggest import provisional_corners, suggest_polygons

    source = front_shot(0.0, shot_id=1)
    source_image = render(source)
    truth = window_corners(0)
    sketch = _snapped(source, truth, seed=4)
    _, depth = source.project(truth)
    top_correct, neighbours, other_found = 0, 0, 0
    for dx in (-4.0, -2.0, 2.0, 4.0, 6.0):
        target = front_shot(dx, shot_id=2)
        image = render(target, seed=3)
        segments = detect_segments(image)
        for wrong in (0.9, 1.1):                 # the depth of the provisional polygon 10% off
            guess = provisional_corners(source, sketch, float(depth.mean()) * wrong)
            found = suggest_polygons(source, source_image, sketch, guess, target, image, segments)
            neighbours += 1
            expected, _ = target.project(truth)
            other, _ = target.project(window_corners(1))
            if found and np.hypot(*(found[0].corners - expected).T).max() < 2.0:
                top_correct += 1
            other_found += any(np.hypot(*(s.corners - other).T).max() < 2.0 for s in found[1:])
            assert all(found[i].score >= found[i + 1].score for i in range(len(found) - 1))
    assert top_correct >= 0.8 * neighbours, (top_correct, neighbours)
    assert other_found >= 1                      # the repeated window is offered too
    # a target that does not see the polygon gets no suggestion
    away = front_shot(0.0, shot_id=3)
    away = Shot(3, "away", away.camera, away.R, away.t + [30.0, 0.0, 0.0])
    assert suggest_polygons(source, source_image, sketch, provisional_corners(source, sketch, 12.0), away,
                            source_image, detect_segments(source_image)) == []


def test_single_shot_on_a_synthetic_network_and_its_reconstruction():
    """The photographer's network of a gable house (synth.photos) and the segments `reconstruct`
    finds in its sparse cloud: a brick facade gets its own plane; the plaster gable end, where the
    cloud has no points, gets none (red) although the back wall's points project inside it."""
    from snapwright.synth import photos
    from snapwright.geometry import newell_normal
    from snapwright.io.pointcloud import PointCloud
    from snapwright.recon import reconstruct

    made = photos.synthesize_network("gable", photos.PhotoSettings(photos=12, width=800, height=600, seed=1))
    truth, network = made.truth, made.network
    diagonal = float(np.linalg.norm(np.ptp(truth.vertices, axis=0)))
    found = reconstruct(PointCloud(network.points), snap=False)
    cloud = prepare_segment_cloud(network.points, found.segments, found.planes)
    walls = [i for i, g in enumerate(truth.groups) if g == "wall"]
    outcome = {}
    for normal, offset in (([0.0, -1.0, 0.0], 0.0), ([-1.0, 0.0, 0.0], 0.0)):      # brick front, gable end
        normal = np.array(normal)
        faces = [i for i in walls if np.allclose(newell_normal(truth.vertices[truth.faces[i]]), normal, atol=1e-3)
                 and abs(truth.vertices[truth.faces[i]][0] @ normal - offset) < 1e-2]
        corners = np.concatenate([truth.vertices[truth.faces[i]] for i in faces])
        for shot in network.shots.values():
            pixels, depth = shot.project(corners)
            towards = shot.center - corners.mean(axis=0)
            if np.all(depth > 0) and np.all((pixels > 0) & (pixels < [800, 600])) and \
                    towards @ normal > 0.6 * np.linalg.norm(towards):
                hull = np.array(shapely.MultiPoint(pixels).convex_hull.exterior.coords)[:-1]
                outcome[offset, tuple(normal)] = (shot, hull, score_segments(shot, hull, cloud))
                break
    shot, hull, front = outcome[0.0, (0.0, -1.0, 0.0)]
    plane = found.planes[front.best]
    assert np.degrees(np.arccos(abs(plane.normal @ [0.0, -1.0, 0.0]))) < 2.0
    assert guidance(scores=front).colour == "green"
    lifted = single_shot_polygon(shot, hull, cloud).corners
    assert np.max(np.abs(lifted @ [0.0, -1.0, 0.0])) < 0.005 * diagonal        # on the facade's plane
    _, _, gable = outcome[0.0, (-1.0, 0.0, 0.0)]
    assert gable.best is None and guidance(scores=gable).colour == "red"


def test_bad_clouds_and_planes_are_refused():
    points = np.zeros((4, 3))
    with pytest.raises(SnapwrightError, match="3 labels for 4 points"):
        prepare_segment_cloud(points, np.zeros(3, int), [WALL_PLANE])
    with pytest.raises(SnapwrightError, match="label 2 has no plane"):
        prepare_segment_cloud(points, np.array([0, 1, 2, -1]), [WALL_PLANE, WALL_PLANE])
    with pytest.raises(SnapwrightError, match="zero or non-finite normal"):
        prepare_segment_cloud(points, np.zeros(4, int), [[0.0, 0.0, 0.0, 1.0]])
    shot = front_shot()
    with pytest.raises(SnapwrightError, match="at least 3"):
        score_segments(shot, [[0, 0], [10, 10]], (points, np.zeros(4, int), [WALL_PLANE]))
    with pytest.raises(SnapwrightError, match="give a plane"):
        single_shot_polygon(shot, [[0, 0], [10, 0], [0, 10]])
