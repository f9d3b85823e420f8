"""Face-by-face comparison of a reconstructed polygon soup with the ground truth of a synthetic scan.

Truth faces that a model would draw as one polygon (coplanar and edge-connected,
such as the strips of a wall around its windows) are merged into one *region*.
Each reconstructed polygon is assigned to the region most of its points come
from (the scan's ``face`` attribute), and each region with enough points is
checked: how many polygons it got, plane angle and offset, corner positions and
vertex count.

Corners are judged where the scan saw them: a true corner in an occlusion hole (or hidden
from every scanner) has no points of its face around it, phase 1 rightly follows the points
there, and closing it is snapping's work (thesis 5.5), not the polygon's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from snapwright.errors import SnapwrightError
from snapwright.geometry import connected_labels, newell_normal
from snapwright.io.mesh import PolygonMesh
from snapwright.io.pointcloud import PointCloud
from snapwright.model import PlanarPolygon, Plane


@dataclass
class Region:
    plane: Plane
    shape: shapely.Polygon | shapely.MultiPolygon   # in the plane's frame
    faces: list[int]

    def corners_3d(self) -> np.ndarray:
        rings = [np.asarray(g.exterior.coords)[:-1] for g in getattr(self.shape, "geoms", [self.shape])]
        return self.plane.to_3d(np.concatenate([_corners(ring) for ring in rings]))


def _corners(ring: np.ndarray, tolerance: float = 1e-3) -> np.ndarray:
    """The ring without vertices lying on the line through their neighbours (within ``tolerance``).

    T-junction removal and hole splitting put such vertices on straight truth edges;
    they are not corners a reconstruction should reproduce.
    """
    ring = list(ring)
    changed = True
    while changed and len(ring) > 3:
        changed = False
        for i in range(len(ring)):
            a, b, c = np.asarray(ring[i - 1]), np.asarray(ring[i]), np.asarray(ring[(i + 1) % len(ring)])
            base = c - a
            length = np.linalg.norm(base)
            if length == 0 or abs(base[0] * (b - a)[1] - base[1] * (b - a)[0]) / length < tolerance:
                del ring[i]
                changed = True
                break
    return np.array(ring)


@dataclass
class FaceReport:
    region: int
    points: int
    polygons: int
    normal_degrees: float
    offset: float            # relative to the diagonal
    corner_error: float      # largest distance from a seen true corner to the nearest polygon vertex / diagonal
    vertices: int
    truth_vertices: int
    unseen_corners: int = 0  # true corners the scan did not see (see seen_corners), left out of corner_error


def truth_regions(truth: PolygonMesh, tolerance: float = 1e-4) -> tuple[list[Region], np.ndarray]:
    """Merged coplanar, edge-connected faces; also the region index of every truth face."""
    planes = []
    for face in truth.faces:
        ring = truth.vertices[face]
        normal = newell_normal(ring)
        planes.append((normal, float(normal @ ring.mean(axis=0))))
    joined = []
    edge_owner: dict[tuple[int, int], int] = {}
    for i, face in enumerate(truth.faces):
        for a, b in zip(face, np.roll(face, -1)):
            key = (int(min(a, b)), int(max(a, b)))
            if key in edge_owner:
                j = edge_owner[key]
                (ni, di), (nj, dj) = planes[i], planes[j]
                if ni @ nj > 1 - 1e-9 and abs(di - dj) < tolerance:
                    joined.append((i, j))
            else:
                edge_owner[key] = i
    label = connected_labels(len(truth.faces), np.array(joined, dtype=np.int64))
    groups: dict[int, list[int]] = {}
    for i in range(len(truth.faces)):
        groups.setdefault(int(label[i]), []).append(i)
    regions, region_of = [], np.zeros(len(truth.faces), dtype=np.int64)
    for faces in groups.values():
        normal, offset = planes[faces[0]]
        plane = Plane(normal, offset)
        pieces = [shapely.Polygon(plane.to_2d(truth.vertices[truth.faces[f]])) for f in faces]
        shape = shapely.union_all(pieces, grid_size=1e-6)
        for f in faces:
            region_of[f] = len(regions)
        regions.append(Region(plane, shape, faces))
    return regions, region_of


def seen_corners(region: Region, points: np.ndarray, corners: np.ndarray, radius: float,
                 share: float = 0.5) -> np.ndarray:
    """Which of the region's true ``corners`` (C, 3) the scan saw: its (N, 3) ``points`` within
    ``radius`` of the corner number at least one and ``share`` of what the region's mean density
    puts on the part of that disc inside the region (a corner's disc is only partly on its face)."""
    density = len(points) / max(region.shape.area, 1e-300)
    flat = region.plane.to_2d(corners)
    discs = shapely.buffer(shapely.points(flat), radius)
    expected = density * shapely.area(shapely.intersection(discs, region.shape))
    near = np.linalg.norm(points[None] - corners[:, None], axis=2) <= radius
    return near.sum(axis=1) >= np.maximum(share * expected, 1)


def point_regions(truth: PolygonMesh, scan: PointCloud) -> tuple[list[Region], np.ndarray, np.ndarray]:
    """The truth regions, the region of every truth face and of every point of a synthetic scan
    (-1 for outliers)."""
    if "face" not in scan.attributes:
        raise SnapwrightError("needs the 'face' attribute of a synthetic scan (the truth face of every point)",
                              "scan")
    regions, region_of = truth_regions(truth)
    face = scan.attributes["face"]
    return regions, region_of, np.where(face >= 0, region_of[np.clip(face, 0, None)], -1)


def fitted_offsets(regions: list[Region], point_region: np.ndarray, points: np.ndarray,
                   min_points: int = 50) -> np.ndarray:
    """(R,) signed offset error of each region's plane fitted by least squares with its true normal
    to its own ``points`` (the efficient estimate under Gaussian noise); NaN with fewer than
    ``min_points``."""
    errors = np.full(len(regions), np.nan)
    for index, region in enumerate(regions):
        own = points[point_region == index]
        if len(own) >= min_points:
            errors[index] = float(region.plane.distance(own).mean())
    return errors


def offset_floor(truth: PolygonMesh, scan: PointCloud, min_points: int = 50) -> tuple[float, int]:
    """The statistical floor of a per-face fit: the largest offset error, relative to the diagonal,
    of planes given the true normals and fitted by least squares to each truth region's own scan
    points (:func:`fitted_offsets`), over the regions holding at least ``min_points``; also that
    region's point count. A model whose faces are fitted face by face cannot be expected to beat
    it: its max distance to the truth is at least about this large."""
    regions, _, point_region = point_regions(truth, scan)
    errors = np.abs(fitted_offsets(regions, point_region, scan.points, min_points))
    if np.all(np.isnan(errors)):
        return 0.0, 0
    worst = int(np.nanargmax(errors))
    return float(errors[worst]) / truth.diagonal, int(np.sum(point_region == worst))


def _own_points(polygon: PlanarPolygon, segments: np.ndarray, scan: PointCloud) -> np.ndarray:
    """Indices of the points of the polygon's segment that lie inside it."""
    index = np.flatnonzero(segments == polygon.segment)
    flat = polygon.plane.to_2d(scan.points[index])
    return index[shapely.contains_xy(polygon.shape, flat[:, 0], flat[:, 1])]


def stray_polygons(polygons: list[PlanarPolygon], segments: np.ndarray, scan: PointCloud) -> list[PlanarPolygon]:
    """The polygons most of whose own points are outliers (the scan's ``face`` -1), or that hold
    none: polygons no truth face asked for (issue 3: outliers do not create polygons)."""
    face = scan.attributes["face"]
    stray = []
    for polygon in polygons:
        own = face[_own_points(polygon, segments, scan)]
        if len(own) == 0 or np.mean(own < 0) > 0.5:
            stray.append(polygon)
    return stray


def compare_faces(polygons: list[PlanarPolygon], segments: np.ndarray, scan: PointCloud, truth: PolygonMesh,
                  min_share: float = 0.01, seen_radius: float = 0.02) -> list[FaceReport]:
    """A report for every truth region holding at least ``min_share`` of the scan's points.

    A true corner counts as seen where the region's points cover its disc of ``seen_radius`` x
    diagonal at least half as densely as the rest of the region (:func:`seen_corners`); the
    corner error is over the seen corners only. The default is twice accept_reconstruct's corner
    tolerance: a disc of 0.01 D holds only two or three points at a corner at the default density,
    too few to tell a hole from chance.
    """
    regions, _, point_region = point_regions(truth, scan)
    counts = np.bincount(point_region[point_region >= 0], minlength=len(regions))
    diagonal = truth.diagonal
    assigned: dict[int, list[PlanarPolygon]] = {}
    for polygon in polygons:
        votes = point_region[_own_points(polygon, segments, scan)]
        votes = votes[votes >= 0]
        if len(votes):
            assigned.setdefault(int(np.bincount(votes).argmax()), []).append(polygon)
    reports = []
    for r, region in enumerate(regions):
        if counts[r] < min_share * len(scan):
            continue
        mine = assigned.get(r, [])
        true_corners = region.corners_3d()
        seen = seen_corners(region, scan.points[point_region == r], true_corners, seen_radius * diagonal)
        if not mine:
            reports.append(FaceReport(r, int(counts[r]), 0, np.inf, np.inf, np.inf, 0, len(true_corners),
                                      int((~seen).sum())))
            continue
        best = max(mine, key=lambda p: p.area)
        cosine = abs(float(best.plane.normal @ region.plane.normal))
        centre = region.plane.to_3d(np.asarray(region.shape.centroid.coords))[0]
        offset = abs(float(best.plane.distance(centre[None])[0])) / diagonal
        vertices = best.exterior_3d()
        gaps = np.linalg.norm(true_corners[seen, None] - vertices[None], axis=2).min(axis=1)
        reports.append(FaceReport(r, int(counts[r]), len(mine), float(np.degrees(np.arccos(min(cosine, 1.0)))),
                                  offset, float(gaps.max(initial=0.0) / diagonal), len(best.exterior),
                                  len(true_corners), int((~seen).sum())))
    return reports
