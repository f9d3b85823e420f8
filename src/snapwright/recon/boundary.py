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

from snapwright.summary import SPACING_SAMPLE, mean_spacing


def alpha_components(flat: np.ndarray, alpha_factor: float, min_points: int
                     ) -> list[tuple[shapely.Polygon, np.ndarray]]:
    """Components of the alpha shape of (N, 2) points with at least ``min_points`` points.

    alpha is ``alpha_factor`` x the points' mean nearest-neighbour spacing. Returns (polygon with
    holes, indices of the component's points) per component, largest first.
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
    alpha = alpha_factor * _mean_spacing(flat, simplices, (ab, bc, ca))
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
    # the kept triangles grouped by component (in their order within each), each component once
    order = np.argsort(component, kind="stable")
    groups = np.split(kept[order], np.cumsum(np.bincount(component, minlength=count))[:-1])
    result = []
    for group in groups:
        triangles = simplices[group]
        vertices = np.unique(triangles)
        if len(vertices) < min_points:
            continue
        union = shapely.coverage_union_all([_triangles(flat, triangles)])
        if isinstance(union, shapely.Polygon):
            # edge-connected triangles unite into one polygon, which holds all their vertices
            if union.area > 0:
                result.append((union, vertices))
            continue
        for polygon in getattr(union, "geoms", [union]):
            if isinstance(polygon, shapely.Polygon) and polygon.area > 0:
                inside = shapely.contains_xy(polygon.buffer(1e-9 * alpha), flat[vertices, 0], flat[vertices, 1])
                if inside.sum() >= min_points:
                    result.append((polygon, vertices[inside]))
    result.sort(key=lambda item: -item[0].area)
    return result


def _mean_spacing(flat: np.ndarray, simplices: np.ndarray, sides: tuple[np.ndarray, ...]) -> float:
    """Mean nearest-neighbour distance of the points, read off their Delaunay triangulation.

    A point's nearest neighbour is always one of its Delaunay neighbours, so the shortest side at
    each vertex is that distance (a KD-tree finds the same, slower). Points the triangulation left
    out (coincident ones) and clouds that summary.mean_spacing would sample go to it instead.
    """
    nearest = np.full(len(flat), np.inf)
    ab, bc, ca = sides
    ends = np.concatenate([simplices[:, 0], simplices[:, 1], simplices[:, 1], simplices[:, 2],
                           simplices[:, 2], simplices[:, 0]])
    np.minimum.at(nearest, ends, np.concatenate([ab, ab, bc, bc, ca, ca]))
    if len(flat) > SPACING_SAMPLE or not np.isfinite(nearest).all():
        return mean_spacing(flat)
    return float(nearest.mean())


def _triangles(flat: np.ndarray, triangles: np.ndarray) -> shapely.MultiPolygon:
    """(T, 3) triangles over the (N, 2) points as one multipolygon, built in one call (GEOS unites
    its parts as it would a collection of T polygons, without T Python objects)."""
    closed = flat[np.column_stack([triangles, triangles[:, :1]])].reshape(-1, 2)
    rings = np.arange(0, len(closed) + 1, 4)
    parts = np.arange(len(triangles) + 1)
    return shapely.from_ragged_array(shapely.GeometryType.MULTIPOLYGON, closed,
                                     (rings, parts, np.array([0, len(triangles)])))[0]
