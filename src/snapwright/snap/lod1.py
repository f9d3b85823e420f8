"""The fallback model of a cloud too sparse for planes, and of an airborne model that neither
snapping nor the 2.5D closure (snap.roofprisms) closes: an LoD1 block.

CityGML's LoD1 is a building's footprint extruded to one roof height. Made from the points alone:
the footprint is their concave hull seen from above, simplified to the smallest feature size; the
roof height the 90th percentile of their heights, the ground the lowest points (or a given height).
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry.polygon import orient

from snapwright.io.mesh import PolygonMesh

ROOF_QUANTILE = 0.9
GROUND_QUANTILE = 0.001
HULL_RATIO = 0.3   # shapely's concave-hull ratio: 0 hugs the points, 1 is the convex hull


def lod1_block(points: np.ndarray, feature: float, ground_z: float | None = None) -> PolygonMesh | None:
    """The block, or None when the points span no area seen from above."""
    footprint = shapely.concave_hull(shapely.MultiPoint(points[:, :2]), ratio=HULL_RATIO)
    if not isinstance(footprint, shapely.Polygon) or footprint.area <= 0:
        footprint = shapely.MultiPoint(points[:, :2]).convex_hull
    if not isinstance(footprint, shapely.Polygon) or footprint.area <= 0:
        return None
    simplified = footprint.simplify(feature)
    if isinstance(simplified, shapely.Polygon) and simplified.is_valid and simplified.area > 0:
        footprint = simplified
    ring = np.asarray(orient(shapely.Polygon(footprint.exterior), 1.0).exterior.coords)[:-1]
    ground = float(np.quantile(points[:, 2], GROUND_QUANTILE)) if ground_z is None else float(ground_z)
    roof = float(np.quantile(points[:, 2], ROOF_QUANTILE))
    if roof <= ground:
        return None
    k = len(ring)
    vertices = np.vstack([np.column_stack([ring, np.full(k, ground)]), np.column_stack([ring, np.full(k, roof)])])
    faces = [np.arange(k, 2 * k), np.arange(k)[::-1]]
    faces += [np.array([i, (i + 1) % k, k + (i + 1) % k, k + i]) for i in range(k)]
    groups = ["roof", "ground"] + ["wall"] * k
    objects = ["roof", "ground"] + [f"wall_{i}" for i in range(k)]
    return PolygonMesh(vertices, faces, groups, objects)
