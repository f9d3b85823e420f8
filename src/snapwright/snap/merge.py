"""Coplanar polygons that the snapping joined become one polygon.

RANSAC may cut one face into several segments, and a segment's alpha shape may fall apart into
several components; after snapping they touch along a shared edge. The building has one face
there, so the model should too: the polygon count is the building's, not the pipeline's.
"""

from __future__ import annotations

import numpy as np
import shapely

from snapwright.model import PlanarPolygon, Plane
from snapwright.snap.search import PARALLEL_SINE, Matches
from snapwright.snap.soup import Soup


def coplanar_groups(soup: Soup, matches: Matches, offset_tolerance: float) -> list[list[int]]:
    """Groups (2 or more) of polygons tied by at least two matches whose planes agree in angle and
    whose vertices lie within ``offset_tolerance`` of each other's planes."""
    ties: dict[tuple[int, int], int] = {}
    for a, b in np.concatenate([matches.vv, matches.ve]).tolist():
        i, j = sorted((int(soup.polygon[a]), int(soup.polygon[b])))
        ties[(i, j)] = ties.get((i, j), 0) + 1
    normals, offsets, positions = soup.normals(), soup.offsets(), soup.positions()
    parent = list(range(soup.polygon_count))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for (i, j), count in ties.items():
        if count < 2 or np.linalg.norm(np.cross(normals[i], normals[j])) > PARALLEL_SINE:
            continue
        if normals[i] @ normals[j] < 0:
            continue   # the two sides of a thin wall are parallel, not one face
        spread = max(np.abs(positions[soup.polygon == j] @ normals[i] - offsets[i]).max(),
                     np.abs(positions[soup.polygon == i] @ normals[j] - offsets[j]).max())
        if spread <= offset_tolerance:
            parent[root(j)] = root(i)
    groups: dict[int, list[int]] = {}
    for i in range(soup.polygon_count):
        groups.setdefault(root(i), []).append(i)
    return [g for g in groups.values() if len(g) > 1]


def merge_coplanar(soup: Soup, matches: Matches, offset_tolerance: float, weld_tolerance: float
                   ) -> tuple[list[PlanarPolygon], int]:
    """The soup's polygons with every coplanar group replaced by its union; also how many merged."""
    polygons = soup.to_polygons()
    groups = coplanar_groups(soup, matches, offset_tolerance)
    if not groups:
        return polygons, 0
    merged_away: set[int] = set()
    replacements: dict[int, PlanarPolygon] = {}
    for group in groups:
        union = _union(soup, [polygons[i] for i in group], weld_tolerance)
        if union is None:
            continue
        replacements[group[0]] = union
        merged_away.update(group[1:])
    result = [replacements.get(i, p) for i, p in enumerate(polygons) if i not in merged_away]
    return result, len(merged_away)


def _union(soup: Soup, group: list[PlanarPolygon], tolerance: float) -> PlanarPolygon | None:
    """One polygon on the least-squares plane of the group's vertices, or None if the union is not
    one simple region (then the parts stay apart)."""
    corners = np.concatenate([p.exterior_3d() for p in group])
    centre = corners.mean(axis=0)
    normal = np.linalg.svd(corners - centre)[2][-1]
    if normal @ group[0].plane.normal < 0:
        normal = -normal
    plane = Plane(normal, float(normal @ centre))
    shapes = []
    for polygon in group:
        rings = [plane.to_2d(polygon.plane.to_3d(r)) for r in (polygon.exterior, *polygon.holes)]
        shapes.append(shapely.Polygon(rings[0], rings[1:]).buffer(0))
    # snapped neighbours share their edge only up to round-off: close the seam, then reopen
    region = shapely.union_all([s.buffer(tolerance, join_style="mitre") for s in shapes]).buffer(-tolerance, join_style="mitre")
    if not isinstance(region, shapely.Polygon) or region.is_empty:
        return None
    region = shapely.simplify(region, tolerance)
    if not isinstance(region, shapely.Polygon) or not region.is_valid:
        return None
    region = shapely.geometry.polygon.orient(region, 1.0)
    segment = max(group, key=lambda p: p.area).segment
    return PlanarPolygon(plane, np.asarray(region.exterior.coords)[:-1],
                         [np.asarray(h.coords)[:-1] for h in region.interiors], segment,
                         next((p.label for p in group if p.label), ""))
