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
from snapwright.recon.regularize import normal_information, regularize_planes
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


def _mirrored(rng, corner, across, down, count, noise):
    """``count`` points on the parallelogram corner + s across + t down, in pairs off the plane by
    +e and -e (e normal with deviation ``noise``): the least-squares plane is the true one exactly,
    while the points' spread tells the noise as any scan's would. Returns (points, unit normal up)."""
    normal = np.cross(across, down)
    normal /= np.linalg.norm(normal) * (1 if normal[2] >= 0 else -1)
    st = rng.uniform(0, 1, (count // 2, 2))
    clean = corner + st[:, :1] * across + st[:, 1:] * down
    off = rng.normal(0, noise, (count // 2, 1)) * normal
    return np.vstack([clean + off, clean - off]), normal


def _house_with_dormer(dormer_pitch: float, roof_pitch: float = 38.2, dormer_points: int = 400):
    """A 10 x 8 m box's walls, a gable roof of ``roof_pitch`` degrees (thousands of points a side)
    and a dormer's two sides of ``dormer_pitch`` (``dormer_points`` over 1.5 m of fall each):
    (points, members, planes, true normals); the dormer's sides are the last two."""
    rng = np.random.default_rng(5)
    p, q = np.radians(roof_pitch), np.radians(dormer_pitch)
    rise = 4 * np.tan(p)
    faces = [_mirrored(rng, np.zeros(3), np.array([10.0, 0, 0]), np.array([0.0, 0, 3]), 4000, NOISE),
             _mirrored(rng, np.array([0.0, 8, 0]), np.array([10.0, 0, 0]), np.array([0.0, 0, 3]), 4000, NOISE),
             _mirrored(rng, np.zeros(3), np.array([0.0, 8, 0]), np.array([0.0, 0, 3]), 4000, NOISE),
             _mirrored(rng, np.array([10.0, 0, 0]), np.array([0.0, 8, 0]), np.array([0.0, 0, 3]), 4000, NOISE),
             _mirrored(rng, np.array([0.0, 0, 3]), np.array([10.0, 0, 0]), np.array([0.0, 4, rise]), 8000, NOISE),
             _mirrored(rng, np.array([0.0, 8, 3]), np.array([10.0, 0, 0]), np.array([0.0, -4, rise]), 8000, NOISE),
             # the dormer's sides face along x, mirrored about its ridge at x = 5
             _mirrored(rng, np.array([3.8, 1, 4]), np.array([0.0, 2, 0]), 1.5 * np.array([np.cos(q), 0, np.sin(q)]),
                       dormer_points, NOISE),
             _mirrored(rng, np.array([6.2, 1, 4]), np.array([0.0, 2, 0]), 1.5 * np.array([-np.cos(q), 0, np.sin(q)]),
                       dormer_points, NOISE)]
    points = np.vstack([f for f, _ in faces])
    ends = np.cumsum([0] + [len(f) for f, _ in faces])
    members = [np.arange(a, b) for a, b in zip(ends[:-1], ends[1:])]
    truth = [n for _, n in faces]
    return points, members, _fitted(points, members, truth), truth


def _slope(normal) -> float:
    return float(np.degrees(np.arccos(min(1.0, abs(normal[2])))))


def _pitch_deviation(points, index, plane) -> float:
    """The standard deviation (degrees) of a face's least-squares slope: sigma / the root of its
    points' squared spread along the fall line."""
    fall = np.array([0, 0, 1.0]) - plane.normal[2] * plane.normal
    spread = (points[index] - points[index].mean(axis=0)) @ (fall / np.linalg.norm(fall))
    sigma = 1.4826 * np.median(np.abs(plane.distance(points[index])))
    return float(np.degrees(sigma / np.sqrt(spread @ spread)))


def test_a_dormer_pitch_the_test_cannot_reject_but_more_likely_real_stays_its_own():
    """The dormer house's case (accept_reconstruct, seed 0: the dormer 0.5 degrees steeper than the
    roof, pooled into it by the 3-deviation test): the dormer pair's slope 0.25 degrees off the
    roof's is about 2.6 of the pair's deviations, which the test passes; pooling would move the
    pair by all of it, further than the 1.4 deviations it could gain. The pair keeps its own pitch."""
    points, members, planes, _ = _house_with_dormer(38.45)
    deviation = np.hypot(*[_pitch_deviation(points, members[k], planes[k]) for k in (6, 7)]) / 2
    assert 1.5 < 0.25 / deviation < 3.0     # the premise: between the bound (sqrt 2) and the test's 3
    result = regularize_planes(planes, members, points)
    for k in (6, 7):
        assert result.relations[k] == "frame pitch"
        assert abs(_slope(result.planes[k].normal) - 38.45) < 1e-3
    for k in (4, 5):
        assert abs(_slope(result.planes[k].normal) - 38.2) < 1e-3


def test_a_dormer_pitch_within_its_deviation_of_the_roof_takes_the_roof_pitch():
    points, members, planes, _ = _house_with_dormer(38.3)
    result = regularize_planes(planes, members, points)
    for k in (6, 7):
        # one deviation off: pooled with the roof, which its few points cannot move
        assert result.relations[k] == "frame pitch"
        assert abs(_slope(result.planes[k].normal) - 38.2) < 0.01


def test_a_well_determined_part_as_far_off_in_its_deviations_shares_the_roof_pitch():
    """Sides of 20 times the points (a hip's triangles): 2.5 of their deviations is 0.05 degrees,
    which pooling costs them at most; they take the roof's pitch exactly, as the test allows."""
    points, members, planes, _ = _house_with_dormer(38.25, dormer_points=8000)
    deviation = np.hypot(*[_pitch_deviation(points, members[k], planes[k]) for k in (6, 7)]) / 2
    assert 1.5 < 0.05 / deviation < 3.0
    result = regularize_planes(planes, members, points)
    for k in (4, 5, 6, 7):
        assert abs(_slope(result.planes[k].normal) - _slope(result.planes[4].normal)) < 1e-9


def test_a_lone_small_face_as_far_off_takes_the_roof_pitch():
    """One dormer side alone (its mirror left out), 0.3 degrees off: 2.3 of its own deviations, no
    part of its own, which the test lets pool."""
    points, members, planes, _ = _house_with_dormer(38.5)
    assert 1.5 < 0.3 / _pitch_deviation(points, members[6], planes[6]) < 3.0
    result = regularize_planes(planes[:7], members[:7], points)
    assert result.relations[6] == "frame pitch"
    assert abs(_slope(result.planes[6].normal) - _slope(result.planes[4].normal)) < 1e-9


def _redrawn_normal_errors(rng, width, height, count, noise, draws):
    """In-plane (e_u, e_v) errors of least-squares normals through ``draws`` redrawn isotropic
    noises on a width x height patch of the plane z = 0 (u = x, v = y), and the last draw's points."""
    clean = np.column_stack([rng.uniform(0, width, count), rng.uniform(0, height, count), np.zeros(count)])
    errors = []
    for _ in range(draws):
        noisy = clean + rng.normal(0, noise, clean.shape)
        normal, _ = fit_plane(noisy)
        normal = normal if normal[2] > 0 else -normal
        errors.append(normal[:2])
    return np.array(errors), noisy


def test_a_narrow_face_is_as_uncertain_of_its_normal_as_redrawn_noise_shows():
    # a chimney side 0.9 x 1.5 m of 250 points under noise 0.09 m (the dormer house's, seed 6)
    rng = np.random.default_rng(3)
    noise = 0.09
    errors, noisy = _redrawn_normal_errors(rng, 0.9, 1.5, 250, noise, 1500)
    local = noisy[:, :2] - noisy[:, :2].mean(axis=0)
    observed = np.diag(errors.T @ errors / len(errors))          # u is the narrow axis
    predicted = np.diag(np.linalg.inv(normal_information(local, noise)))
    assert np.all(np.abs(predicted / observed - 1) < 0.15)
    naive = np.diag(np.linalg.inv(local.T @ local / noise ** 2))
    assert observed[0] / naive[0] > 1.3    # sigma^2 S^-1 alone claims more certainty


def test_a_wide_face_keeps_the_first_order_information():
    rng = np.random.default_rng(4)
    local = rng.uniform(-5, 5, (5000, 2))
    information = normal_information(local, 0.02)
    assert np.allclose(information, local.T @ local / 0.02 ** 2, rtol=2e-3)
