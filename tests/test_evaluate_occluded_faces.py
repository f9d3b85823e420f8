"""The face-by-face check of a scan with holes and outliers: only the true corners the scan saw
are judged (evaluate.faces.seen_corners), a seen corner the polygon misses still counts, and
polygons made of outliers are found (evaluate.faces.stray_polygons); the per-face fitting floor
(evaluate.faces.offset_floor) is the offset error of the points themselves."""

from __future__ import annotations

import numpy as np

from snapwright.evaluate.faces import compare_faces, offset_floor, seen_corners, stray_polygons, truth_regions
from snapwright.io import PointCloud, PolygonMesh
from snapwright.model import PlanarPolygon, Plane

SQUARE = PolygonMesh(np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], dtype=np.float64), [[0, 1, 2, 3]])


def holed_square_scan() -> PointCloud:
    """A 1 cm grid on the unit square with an occlusion's disc of radius 0.3 taken at (1, 1)."""
    grid = np.stack(np.meshgrid(np.arange(0.005, 1, 0.01), np.arange(0.005, 1, 0.01)), axis=-1).reshape(-1, 2)
    grid = grid[np.linalg.norm(grid - (1, 1), axis=1) > 0.3]
    points = np.column_stack([grid, np.zeros(len(grid))])
    return PointCloud(points, None, None, {"face": np.zeros(len(points), dtype=np.int32)})


def test_a_corner_in_an_occlusion_hole_is_not_seen_and_the_others_are():
    scan = holed_square_scan()
    region = truth_regions(SQUARE)[0][0]
    corners = region.corners_3d()
    seen = seen_corners(region, scan.points, corners, 0.07)
    hidden = np.all(np.isclose(corners[:, :2], 1), axis=1)
    assert hidden.sum() == 1 and (seen == ~hidden).all()


def test_the_corner_error_is_over_the_seen_corners():
    scan = holed_square_scan()
    plane = Plane(np.array([0.0, 0.0, 1.0]), 0.0)
    segments = np.zeros(len(scan), dtype=np.int64)
    # the polygon the points give (the hole cut off by a chord) and one that also cuts a seen corner
    visible = np.array([(0, 0, 0), (1, 0, 0), (1, 0.7, 0), (0.7, 1, 0), (0, 1, 0)], dtype=np.float64)
    short = np.array([(0, 0, 0), (0.8, 0, 0), (1, 0.2, 0), (1, 0.7, 0), (0.7, 1, 0), (0, 1, 0)], dtype=np.float64)
    reports = {}
    for name, corners in (("visible", visible), ("short", short)):
        polygon = PlanarPolygon(plane, plane.to_2d(corners), [], 0)
        [reports[name]] = compare_faces([polygon], segments, scan, SQUARE, seen_radius=0.05)
    assert reports["visible"].unseen_corners == 1 and reports["visible"].corner_error < 1e-9
    # the seen corner (1, 0) is 0.2 from the nearest vertex: 0.2 / sqrt(2) of the diagonal
    assert abs(reports["short"].corner_error - 0.2 / np.sqrt(2)) < 1e-9


def test_a_polygon_of_outliers_is_stray_and_the_face_polygon_is_not():
    scan = holed_square_scan()
    rng = np.random.default_rng(0)
    outliers = np.column_stack([rng.uniform(2, 3, (40, 2)), np.full(40, 0.5)])
    cloud = PointCloud(np.vstack([scan.points, outliers]), None, None,
                       {"face": np.r_[scan.attributes["face"], np.full(40, -1, dtype=np.int32)]})
    segments = np.r_[np.zeros(len(scan), dtype=np.int64), np.ones(40, dtype=np.int64)]
    plane, raised = Plane(np.array([0.0, 0.0, 1.0]), 0.0), Plane(np.array([0.0, 0.0, 1.0]), 0.5)
    face = PlanarPolygon(plane, plane.to_2d(SQUARE.vertices), [], 0)
    clutter = PlanarPolygon(raised, raised.to_2d(np.array([(2, 2, 0.5), (3, 2, 0.5), (3, 3, 0.5), (2, 3, 0.5)])), [], 1)
    assert [p.segment for p in stray_polygons([face, clutter], segments, cloud)] == [1]


def test_the_offset_floor_is_the_mean_offset_of_the_face_points_and_skips_small_faces():
    scan = holed_square_scan()
    rng = np.random.default_rng(1)
    noisy = scan.points + rng.normal(0, 0.01, scan.points.shape)
    floor, points = offset_floor(SQUARE, PointCloud(noisy, None, None, scan.attributes))
    assert points == len(noisy)
    assert abs(floor - abs(noisy[:, 2].mean()) / np.sqrt(2)) < 1e-12
    # about one standard error of the mean: 0.01 / sqrt(N), far below the noise itself
    assert floor * np.sqrt(2) < 4 * 0.01 / np.sqrt(len(noisy))
    assert offset_floor(SQUARE, scan, min_points=len(noisy) + 1) == (0.0, 0)
