"""Plane regularization (recon.regularize): small faces take the building's relations their own
uncertainty allows, well-determined faces that are really off keep their fit (issues 3 and 4)."""

from __future__ import annotations

import numpy as np
import pytest

from snapwright.errors import SnapwrightError
from snapwright.evaluate import evaluate_against_reference
from snapwright.model import Plane
from snapwright.recon import reconstruct
from snapwright.recon.planes import fit_plane
from snapwright.recon.regularize import regularize_planes
from snapwright.synth import ScanSettings, make_building, simulate_scan

NOISE = 0.02


def _rectangle(rng, corner, along, up, count):
    """``count`` noisy points on the rectangle corner + [0, 1] along + [0, 1] up, and its unit normal."""
    normal = np.cross(along, up)
    normal /= np.linalg.norm(normal)
    st = rng.uniform(0, 1, (count, 2))
    clean = corner + st[:, :1] * along + st[:, 1:] * up
    return clean + rng.normal(0, NOISE, (count, 1)) * normal, normal


def _box_and_chimney(seed):
    """A 10 x 8 x 6 m box with its front wall turned 3 degrees out of square, and a 0.6 m chimney
    on its flat roof: (points, members, true normals, true planes' points) per face."""
    rng = np.random.default_rng(seed)
    turn = np.radians(3.0)
    front = np.array([np.cos(turn), np.sin(turn), 0.0]) * 8
    faces = [
        _rectangle(rng, np.zeros(3), np.array([0.0, 10, 0]), np.array([0.0, 0, 6]), 6000),    # west wall
        _rectangle(rng, np.zeros(3), np.array([0.0, 0, 6]), front, 6000),                      # front, turned
        _rectangle(rng, np.array([0.0, 10, 0]), np.array([8.0, 0, 0]), np.array([0.0, 0, 6]), 6000),  # back
        _rectangle(rng, np.array([0.0, 0, 6]), np.array([8.0, 0, 0]), np.array([0.0, 10, 0]), 8000),  # roof
        _rectangle(rng, np.array([3.0, 4, 6]), np.array([0.0, 0, 0.6]), np.array([0.0, 0.6, 0]), 100),  # chimney west
        _rectangle(rng, np.array([3.0, 4, 6.6]), np.array([0.6, 0, 0]), np.array([0.0, 0.6, 0]), 100),  # chimney top
    ]
    points = np.vstack([p for p, _ in faces])
    ends = np.cumsum([0] + [len(p) for p, _ in faces])
    members = [np.arange(a, b) for a, b in zip(ends[:-1], ends[1:])]
    return points, members, [n for _, n in faces]


def _fitted(points, members, truth):
    planes = []
    for index, normal in zip(members, truth):
        fitted, offset = fit_plane(points[index])
        planes.append(Plane(fitted, offset) if fitted @ normal > 0 else Plane(-fitted, -offset))
    return planes


def _degrees(a, b):
    return float(np.degrees(np.arccos(min(1.0, abs(a @ b)))))


def _worst_distance(plane, clean_points):
    return float(np.abs(plane.distance(clean_points)).max())


def test_small_faces_take_the_exact_relation_and_come_nearer_the_truth():
    for seed in range(3):
        points, members, truth = _box_and_chimney(seed)
        planes = _fitted(points, members, truth)
        result = regularize_planes(planes, members, points)
        side, top = 4, 5
        # the fits the chimney's hundred points allow are off by tenths of a degree or more
        assert _degrees(planes[side].normal, truth[side]) > 0.1
        assert result.relations[side] == "frame wall" and result.relations[top] == "horizontal"
        assert _degrees(result.planes[top].normal, truth[top]) < 1e-5   # level but for its frame (FRAME_TILT)
        # the frame comes from the west and back walls (the turned front makes none of its own
        # axes): a few hundredths of a degree from the truth at most
        assert _degrees(result.planes[side].normal, truth[side]) < 0.05
        for k in (side, top):
            # the face's own extent: its points without the noise
            extent = points[members[k]] - np.outer(planes[k].distance(points[members[k]]), planes[k].normal)
            true_offset = truth[k] @ points[members[k]].mean(axis=0)   # noise averages out over 100 points
            exact = Plane(truth[k], true_offset)
            before = _worst_distance(planes[k], exact.to_3d(exact.to_2d(extent)))
            after = _worst_distance(result.planes[k], exact.to_3d(exact.to_2d(extent)))
            assert after < before


def test_a_face_three_degrees_out_of_square_with_many_points_keeps_its_fit():
    for seed in range(3):
        points, members, truth = _box_and_chimney(seed)
        planes = _fitted(points, members, truth)
        result = regularize_planes(planes, members, points)
        front = 1
        # vertical it is (and a frame of its own); square with the others it is not
        assert _degrees(result.planes[front].normal, np.array([1.0, 0, 0])) > 2.9
        assert _degrees(result.planes[front].normal, planes[front].normal) < 0.01
        assert _degrees(result.planes[front].normal, truth[front]) < 0.05
        # the large, well-determined faces barely move
        for k in (0, 2, 3):
            assert _degrees(result.planes[k].normal, planes[k].normal) < 0.02


def test_the_offset_is_refitted_with_the_normal_held():
    points, members, truth = _box_and_chimney(0)
    planes = _fitted(points, members, truth)
    result = regularize_planes(planes, members, points)
    for plane, index in zip(result.planes, members):
        # least squares with the normal held: the mean residual is zero
        assert abs(plane.distance(points[index]).mean()) < 1e-9


def test_mismatched_planes_and_members_are_refused():
    points, members, truth = _box_and_chimney(0)
    with pytest.raises(SnapwrightError, match="members"):
        regularize_planes(_fitted(points, members, truth), members[:-1], points)


def test_the_dormer_house_comes_nearer_the_truth():
    truth = make_building("dormer", 0, details=False)
    scan = simulate_scan(truth, ScanSettings(noise=0.005, scanners="all", seed=0))
    result = reconstruct(scan)
    assert result.snapping["watertight"] and len(set(result.mesh.objects)) == 18   # the truth's faces
    # its chimney's and dormer's faces were off by up to 0.0016 D with every segment's own fit
    assert evaluate_against_reference(result.mesh, truth, samples=50_000)["model_to_reference"]["max"] < 0.001
