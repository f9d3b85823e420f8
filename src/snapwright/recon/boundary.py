"""Connected components of a segment and their ordered boundaries, by 2D alpha shapes.

The alpha shape is read off the Delaunay triangulation of the projected points
(Edelsbrunner and Muecke 1994): a triangle belongs to it when its circumradius is
at most ``alpha``.  The kept triangles form a coverage; their union per
connected component is a polygon whose exterior and interiors are the ordered
boundary and the boundaries of holes.
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import Delaunay, QhullError


def alpha_components(flat: np.ndarray, alpha: float, min_points: int) -> list[tuple[shapely.Polygon, np.ndarray]]:
    """Components of the alpha shape of (N, 2) points with at least ``min_points`` points.

    Returns (polygon with holes, indices of the component's points) per component,
    largest first.
    """
    if len(flat) < 3:
        return []
    try:
        triangulation = Delaunay(flat)
    except QhullError:
        return []   # all points collinear: no area
    simplices = triangulation.simplices
    a, b, c = (flat[simplices[:, k]] for k in range(3))
    ab, bc, ca = np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1), np.linalg.norm(a - c, axis=1)
    area = 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = ab * bc * ca / (4 * area)
    kept = np.flatnonzero(np.isfinite(radius) & (radius <= alpha))
    if len(kept) == 0:
        return []
    # triangles are connected when they share an edge
    neighbours = triangulation.neighbors[kept]
    position = np.full(len(simplices), -1)
    position[kept] = np.arange(len(kept))
    rows = np.repeat(np.arange(len(kept)), 3)
    cols = position[neighbours.ravel().clip(min=0)]
    link = (neighbours.ravel() >= 0) & (cols >= 0)
    graph = coo_matrix((np.ones(link.sum()), (rows[link], cols[link])), shape=(len(kept), len(kept)))
    count, component = connected_components(graph, directed=False)
    result = []
    for label in range(count):
        triangles = simplices[kept[component == label]]
        vertices = np.unique(triangles)
        if len(vertices) < min_points:
            continue
        polygons = shapely.polygons(flat[triangles])
        union = shapely.coverage_union_all(polygons)
        for polygon in getattr(union, "geoms", [union]):
            if isinstance(polygon, shapely.Polygon) and polygon.area > 0:
                inside = shapely.contains_xy(polygon.buffer(1e-9 * alpha), flat[vertices, 0], flat[vertices, 1])
                if inside.sum() >= min_points:
                    result.append((polygon, vertices[inside]))
    result.sort(key=lambda item: -item[0].area)
    return result
