"""Coplanar polygons that the snapping joined become one polygon.

RANSAC may cut one face into several segments, and a segment's alpha shape may fall apart into
several components; after snapping they touch along a shared edge. The building has one face
there, so the model should too: the polygon count is the building's, not the pipeline's.
"""

from __future__ import annotations

import numpy as np
import shapely

from snapwright.geometry import connected_labels
from snapwright.model import PlanarPolygon, Plane
from snapwright.snap.search import Matches
from snapwright.snap.soup import Soup, cross

# Planes this close in angle, whose vertices also lie within the offset tolerance of each other's
# planes, are one face cut in two by the segmentation (a small tilt is what RANSAC gives a
# segment that straddles two walls); genuinely distinct faces meeting at a few degrees are rare
# in buildings and would have to be larger than the tolerance apart to stay distinct.
MERGE_SINE = np.sin(np.radians(5.0))


def coplanar_groups(soup: Soup, matches: Matches, offset_tolerance: float) -> list[list[int]]:
    """Groups (2 or more) of polygons tied by at least two matches whose planes agree in angle and
    whose vertices lie within ``offset_tolerance`` of each other's planes."""
    ties: dict[tuple[int, int], int] = {}
    for a, b in np.concatenate([matches.vv, matches.ve]).tolist():
        i, j = sorted((int(soup.polygon[a]), int(soup.polygon[b])))
        ties[(i, j)] = ties.get((i, j), 0) + 1
    normals, offsets, positions = soup.normals(), soup.offsets(), soup.positions()
    candidates = set(ties)
    # pieces of one face that overlap instead of touching (the segmentation cut the face badly)
    for i in range(soup.polygon_count):
        for j in range(i + 1, soup.polygon_count):
            if (i, j) not in candidates and np.linalg.norm(cross(normals[i], normals[j])) <= MERGE_SINE:
                if soup.shape(i).intersects(shapely.Polygon(soup.to_frame(i, positions[soup.rings_of(j)[0]]))):
                    candidates.add((i, j))
                    ties[(i, j)] = 2
    joined = []
    for (i, j), count in ties.items():
        if count < 2 or np.linalg.norm(cross(normals[i], normals[j])) > MERGE_SINE:
            continue
        if normals[i] @ normals[j] < 0:
            continue   # the two sides of a thin wall are parallel, not one face
        # the smaller piece must lie on the larger one's plane (a small piece may be tilted)
        small, large = (i, j) if soup.shape(i).area < soup.shape(j).area else (j, i)
        spread = np.abs(positions[soup.polygon == small] @ normals[large] - offsets[large]).max()
        if spread <= offset_tolerance:
            joined.append((i, j))
    label = connected_labels(soup.polygon_count, np.array(joined, dtype=np.int64))
    groups = [np.flatnonzero(label == k).tolist() for k in range(int(label.max()) + 1)] if len(label) else []
    return [g for g in groups if len(g) > 1]


def merge_coplanar(soup: Soup, matches: Matches, offset_tolerance: float, seam: float,
                   min_hole: float) -> tuple[list[PlanarPolygon], int]:
    """The soup's polygons with every coplanar group replaced by its union; also how many merged.

    Gaps and slivers up to ``seam`` wide between the parts are smoothed away; holes of the union
    narrower than ``min_hole`` are gaps between the parts and are filled.
    """
    polygons = soup.to_polygons()
    groups = coplanar_groups(soup, matches, offset_tolerance)
    if not groups:
        return polygons, 0
    merged_away: set[int] = set()
    replacements: dict[int, PlanarPolygon] = {}
    for group in groups:
        union = _union(soup, [polygons[i] for i in group], seam, min_hole)
        if union is None:
            continue
        replacements[group[0]] = union
        merged_away.update(group[1:])
    result = [replacements.get(i, p) for i, p in enumerate(polygons) if i not in merged_away]
    return result, len(merged_away)


def _narrowest(shape: shapely.Polygon) -> float:
    box = np.asarray(shape.minimum_rotated_rectangle.exterior.coords)
    return float(np.linalg.norm(np.diff(box[:3], axis=0), axis=1).min())


def _union(soup: Soup, group: list[PlanarPolygon], tolerance: float, min_hole: float) -> PlanarPolygon | None:
    """One polygon on the least-squares plane of the group's vertices, or None if the union is not
    one simple region (then the parts stay apart)."""
    corners = np.concatenate([p.exterior_3d() for p in group])
    # each piece's vertices weighted by its area: the plane follows the bulk of the face
    weights = np.sqrt(np.concatenate([np.full(len(p.exterior), p.area / len(p.exterior)) for p in group]))
    centre = np.average(corners, axis=0, weights=weights ** 2)
    normal = np.linalg.svd((corners - centre) * weights[:, None])[2][-1]
    if normal @ group[0].plane.normal < 0:
        normal = -normal
    plane = Plane(normal, float(normal @ centre))
    shapes = []
    for polygon in group:
        rings = [plane.to_2d(polygon.plane.to_3d(r)) for r in (polygon.exterior, *polygon.holes)]
        shapes.append(shapely.Polygon(rings[0], rings[1:]).buffer(0))
    # pieces meet only up to the snapping's gaps and the segmentation's ragged cuts: a closing
    # fills the seams, an opening removes the slivers and spikes they leave (mitred, so that
    # corners stay sharp), and simplifying drops the vertices left on straight runs
    region = shapely.union_all([s.buffer(tolerance, join_style="mitre") for s in shapes])
    region = region.buffer(-2 * tolerance, join_style="mitre").buffer(tolerance, join_style="mitre")
    if not isinstance(region, shapely.Polygon) or region.is_empty:
        return None
    region = shapely.simplify(region, tolerance / 2)
    if not isinstance(region, shapely.Polygon) or not region.is_valid:
        return None
    # gaps the snapping closed all around are enclosed by the union: not openings of the face
    holes = [h for h in region.interiors if _narrowest(shapely.Polygon(h)) >= min_hole]
    region = shapely.geometry.polygon.orient(shapely.Polygon(region.exterior, holes), 1.0)
    segment = max(group, key=lambda p: p.area).segment
    return PlanarPolygon(plane, np.asarray(region.exterior.coords)[:-1],
                         [np.asarray(h.coords)[:-1] for h in region.interiors], segment,
                         next((p.label for p in group if p.label), ""))
