"""Multi-shot sketching (thesis 6.4.1, with the plane adjustment of 6.4.2): a polygon sketched in
several shots, each corner triangulated by the homogeneous DLT over all its views (Hartley and
Zisserman, Multiple View Geometry, 12.2), a least-squares plane through the corners, and the plane
replaced by a candidate segment's plane when the two normals are within 10 degrees.

Conditioning (HZ 4.4): image points enter as undistorted normalised camera coordinates (K^-1 and
the lens model removed, so every row of the system is of order one) and the world is moved and
scaled so that the cameras' centres have their mean at the origin and unit mean distance from it;
the solution is mapped back afterwards.

After an adjustment the corners are re-lifted onto the adopted plane: each corner is the point of
the plane whose DLT residual over all views is least (the DLT restricted to the plane's 2D frame),
or, with ``relift=False``, the triangulated corner projected orthogonally onto the plane.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.geometry import plane_frame
from snapwright.photo.network import Shot
from snapwright.photo.single_shot import plane_array
from snapwright.photo.sketch import check_sketch

#: normals closer than this (degrees) adopt the candidate segment's plane
ADJUST_DEGREES = 10.0


@dataclass(frozen=True)
class Triangulation:
    """The polygon from K corners seen in V shots.

    ``corners`` (K, 3) the final corners (on ``plane``); ``triangulated`` (K, 3) the plain DLT
    corners; ``plane`` (4,) nx ny nz d; ``fitted`` (4,) the least-squares plane through the DLT
    corners; ``adjusted`` whether the candidate's plane was adopted; ``angle`` degrees between the
    fitted and the candidate normals (None without a candidate); ``residuals`` (V, K) and
    ``triangulated_residuals`` (V, K) reprojection errors in pixels of the final and the DLT
    corners; ``planarity`` (K,) distances of the DLT corners from the fitted plane (world units)."""

    corners: np.ndarray
    triangulated: np.ndarray
    plane: np.ndarray
    fitted: np.ndarray
    adjusted: bool
    angle: float | None
    residuals: np.ndarray
    triangulated_residuals: np.ndarray
    planarity: np.ndarray


def _normalised(shot: Shot, pixels: np.ndarray) -> np.ndarray:
    """Undistorted normalised camera coordinates (N, 2) of (N, 2) pixels of ``shot``."""
    camera = shot.camera
    return camera.undistort(camera.normalised(np.asarray(pixels, dtype=np.float64).reshape(-1, 2)))


def _conditioning(shots: Sequence[Shot]) -> tuple[np.ndarray, float]:
    centres = np.array([s.center for s in shots])
    mean = centres.mean(axis=0)
    scale = float(np.mean(np.linalg.norm(centres - mean, axis=1)))
    return mean, (scale if scale > 0 else 1.0)


def _systems(shots: Sequence[Shot], xy: np.ndarray, mean: np.ndarray, scale: float) -> np.ndarray:
    """(V, K, 2, 4) DLT rows: per view and corner the two rows x P3 - P1, y P3 - P2 of the
    conditioned camera matrix [R | t] T, T taking conditioned to world coordinates."""
    T = np.eye(4)
    T[:3, :3] *= scale
    T[:3, 3] = mean
    rows = []
    for v, shot in enumerate(shots):
        P = np.column_stack([shot.R, shot.t]) @ T
        x, y = xy[v, :, 0:1], xy[v, :, 1:2]
        rows.append(np.stack([x * P[2] - P[0], y * P[2] - P[1]], axis=1))
    return np.array(rows)


def triangulate_points(shots: Sequence[Shot], pixels: Sequence[np.ndarray], *,
                       min_angle: float = 1.0) -> np.ndarray:
    """(K, 3) world points from (K, 2) pixels of the same K points in each of V >= 2 shots.

    A SnapwrightError for fewer than 2 shots, mismatched corner counts, views whose rays through a
    point are all within ``min_angle`` degrees of each other (no baseline) or a point that lands
    behind a camera."""
    shots = list(shots)
    if len(shots) < 2:
        raise SnapwrightError(f"triangulation needs at least 2 shots, got {len(shots)}", "shots")
    if len(pixels) != len(shots):
        raise SnapwrightError(f"{len(pixels)} pixel sets for {len(shots)} shots", "pixels")
    views = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in pixels]
    count = len(views[0])
    if count == 0:
        raise SnapwrightError("no points to triangulate", "pixels")
    if any(len(v) != count for v in views):
        raise SnapwrightError(f"every shot needs the same {count} corners, got {[len(v) for v in views]}", "pixels")
    if not all(np.all(np.isfinite(v)) for v in views):
        raise SnapwrightError("NaN or infinite pixel coordinates", "pixels")
    centres = np.array([s.center for s in shots])
    if np.max(np.linalg.norm(centres - centres[0], axis=1)) <= 1e-9 * max(1.0, float(np.abs(centres).max())):
        raise SnapwrightError("all shots share one centre: no baseline to triangulate from", "shots")
    rays = np.array([shot.ray(v) for shot, v in zip(shots, views)])             # (V, K, 3)
    cosines = np.einsum("ikd,jkd->kij", rays, rays)
    widest = np.degrees(np.arccos(np.clip(cosines.min(axis=(1, 2)), -1.0, 1.0)))  # (K,)
    if np.any(widest < min_angle):
        bad = np.flatnonzero(widest < min_angle)
        raise SnapwrightError(f"degenerate views: the rays through corner(s) {bad.tolist()[:5]} meet at "
                              f"{widest[bad].min():.2f} degrees at most (need {min_angle:g}); "
                              "sketch in shots further apart", "shots")
    xy = np.array([_normalised(shot, v) for shot, v in zip(shots, views)])      # (V, K, 2)
    mean, scale = _conditioning(shots)
    A = _systems(shots, xy, mean, scale)                                        # (V, K, 2, 4)
    A = np.transpose(A, (1, 0, 2, 3)).reshape(count, 2 * len(shots), 4)
    A = A / np.linalg.norm(A, axis=2, keepdims=True)
    _, _, vt = np.linalg.svd(A)
    X = vt[:, -1, :]
    if np.any(np.abs(X[:, 3]) < 1e-12):
        raise SnapwrightError("a corner triangulates to infinity (parallel rays)", "shots")
    points = mean + scale * X[:, :3] / X[:, 3:4]
    depth = np.array([points @ shot.R[2] + shot.t[2] for shot in shots])
    if np.any(depth <= 0):
        raise SnapwrightError("a triangulated corner lies behind a shot: the sketches do not match", "pixels")
    return points


def fit_plane(points: np.ndarray) -> np.ndarray:
    """(4,) least-squares plane nx ny nz d through (K >= 3, 3) points not on one line."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(points) < 3:
        raise SnapwrightError(f"a plane needs at least 3 points, got {len(points)}", "points")
    centre = points.mean(axis=0)
    _, sv, vt = np.linalg.svd(points - centre)
    if sv[1] <= 1e-9 * max(sv[0], 1e-300):
        raise SnapwrightError("the corners lie on one line: no plane", "points")
    normal = vt[2]
    return np.array([*normal, normal @ centre])


def lift_onto_plane(shots: Sequence[Shot], pixels: Sequence[np.ndarray], plane) -> np.ndarray:
    """(K, 3) points of ``plane`` (4,) whose DLT residual over all views is least: X = o + a u + b v
    solved from the same rows as :func:`triangulate_points`, restricted to the plane."""
    shots = list(shots)
    row = plane_array([plane])[0]
    normal, offset = row[:3], row[3]
    u, v = plane_frame(normal)
    mean, scale = _conditioning(shots)
    origin = (normal * offset - mean) / scale                        # the frame in conditioned space
    H = np.zeros((4, 3))
    H[:3, 0], H[:3, 1], H[:3, 2], H[3, 2] = u, v, origin, 1.0
    views = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in pixels]
    count = len(views[0])
    xy = np.array([_normalised(shot, p) for shot, p in zip(shots, views)])
    A = _systems(shots, xy, mean, scale)
    A = np.transpose(A, (1, 0, 2, 3)).reshape(count, 2 * len(shots), 4) @ H   # (K, 2V, 3)
    A = A / np.maximum(np.linalg.norm(A, axis=2, keepdims=True), 1e-300)
    _, _, vt = np.linalg.svd(A)
    ab = vt[:, -1, :]
    if np.any(np.abs(ab[:, 2]) < 1e-12):
        raise SnapwrightError("a corner's rays run parallel to the plane", "plane")
    flat = ab[:, :2] / ab[:, 2:3]
    return normal * offset + scale * (flat[:, :1] * u + flat[:, 1:2] * v)


def reprojection_residuals(shots: Sequence[Shot], pixels: Sequence[np.ndarray], points: np.ndarray) -> np.ndarray:
    """(V, K) pixel distances between the sketched corners and the projections of ``points``."""
    out = []
    for shot, p in zip(shots, pixels):
        projected, _ = shot.project(points)
        out.append(np.hypot(*(projected - np.asarray(p, dtype=np.float64).reshape(-1, 2)).T))
    return np.array(out)


def triangulate_polygon(shots: Sequence[Shot], sketches: Sequence[np.ndarray], candidate=None, *,
                        max_angle: float = ADJUST_DEGREES, relift: bool = True,
                        min_angle: float = 1.0) -> Triangulation:
    """The 3D polygon from the same polygon sketched in each of ``shots`` (``sketches[i]`` (K, 2)
    pixels of shot i, corners in the same order). ``candidate`` is a segment's plane (4,) or
    :class:`snapwright.model.Plane`, adopted when its normal is within ``max_angle`` degrees of the
    least-squares plane's (up to orientation)."""
    shots = list(shots)
    if len(sketches) != len(shots):
        raise SnapwrightError(f"{len(sketches)} sketches for {len(shots)} shots", "sketches")
    corners = []
    for i, sketch in enumerate(sketches):
        checked = np.asarray(sketch, dtype=np.float64)
        check_sketch(checked, f"sketch {i}")
        corners.append(checked.reshape(-1, 2))
    points = triangulate_points(shots, corners, min_angle=min_angle)
    fitted = fit_plane(points)
    toward = np.mean([s.center for s in shots], axis=0) - points.mean(axis=0)
    if fitted[:3] @ toward < 0:                                    # face the cameras
        fitted = -fitted
    plane, final, adjusted, angle = fitted, points, False, None
    if candidate is not None:
        row = plane_array([candidate])[0]
        angle = float(np.degrees(np.arccos(np.clip(abs(row[:3] @ fitted[:3]), 0.0, 1.0))))
        if angle <= max_angle:
            plane, adjusted = row, True
            if relift:
                final = lift_onto_plane(shots, corners, row)
            else:
                final = points - np.outer(points @ row[:3] - row[3], row[:3])
    if not adjusted:
        final = points - np.outer(points @ fitted[:3] - fitted[3], fitted[:3])
    planarity = np.abs(points @ fitted[:3] - fitted[3])
    return Triangulation(final, points, plane, fitted, adjusted, angle,
                         reprojection_residuals(shots, corners, final),
                         reprojection_residuals(shots, corners, points), planarity)
