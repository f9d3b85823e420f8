"""Roof polygons seen from above, overlaid into regions that each lie under one roof plane.

The 2D half of the 2.5D closure (:mod:`snapwright.snap.roofprisms`): the roof polygons (non-vertical
planes) are projected to the ground plane, each outline snapped onto the larger ones within a
tolerance so near-coincident edges become one, and overlaid with the footprint's outline (gaps
between parts narrower than twice the tolerance closed) into a planar partition. Each cell takes
the roof of the polygon covering it; where several do, the plane the cell's points lie on, else the
higher one; cells no polygon covers (closed gaps) and slivers of the overlay take a neighbour's roof.
Cells of one roof merge into regions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.polygon import orient

from snapwright.model import PlanarPolygon
from snapwright.snap.extrude import WALL_SINE

SLIVER_WIDTH = 0.1   # x tolerance: cells thinner than this on average are slivers of the overlay
PINCH_FILL = 0.25    # x tolerance: the reach of the filling where the outline touches itself
SMALLEST = 1e-4      # x tolerance: the side of the smallest roof kept, seen from above


@dataclass
class Roof:
    index: int                 # position in the input list of polygons
    normal: np.ndarray         # unit, pointing up
    offset: float
    shape: shapely.Geometry    # seen from above

    def height(self, xy: np.ndarray) -> np.ndarray:
        """(N,) heights of the plane over (N, 2) ground positions."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        return (self.offset - xy @ self.normal[:2]) / self.normal[2]


def roof_regions(polygons: list[PlanarPolygon], tolerance: float, points: np.ndarray | None,
                 band: float) -> tuple[list[Roof], list[tuple[int, shapely.Polygon]]]:
    """The roofs among ``polygons`` and the partition's regions as (roof position, polygon
    counter-clockwise). ``points`` within ``band`` of a plane support it where roofs overlap."""
    roofs = roof_outlines(polygons, tolerance)
    if not roofs:
        return [], []
    snap_outlines(roofs, tolerance)
    outline = footprint([r.shape for r in roofs], tolerance)
    lines = shapely.union_all([r.shape.boundary for r in roofs] + [outline.boundary])
    cells = [c for c in shapely.get_parts(shapely.polygonize([lines]))
             if outline.contains(c.representative_point())]
    owner = owners(cells, roofs, tolerance, points, band)
    return roofs, regions(cells, owner)


def roof_outlines(polygons: list[PlanarPolygon], tolerance: float) -> list[Roof]:
    """Non-vertical polygons seen from above, largest first (they lead when outlines are snapped)."""
    roofs = []
    for index, polygon in enumerate(polygons):
        normal, offset = polygon.plane.normal, polygon.plane.offset
        if abs(normal[2]) <= WALL_SINE:
            continue
        if normal[2] < 0:
            normal, offset = -normal, -offset
        rings = [polygon.plane.to_3d(r)[:, :2] for r in (polygon.exterior, *polygon.holes)]
        shape = polygonal(shapely.make_valid(shapely.Polygon(rings[0], rings[1:])))
        if shape.area > (SMALLEST * tolerance) ** 2:
            roofs.append(Roof(index, normal, float(offset), shape))
    return sorted(roofs, key=lambda r: -r.shape.area)


def polygonal(shape: shapely.Geometry) -> shapely.Geometry:
    """The polygons of a geometry (make_valid and snapping may leave lines and points beside them)."""
    parts = [p for p in shapely.get_parts(shape) if isinstance(p, shapely.Polygon) and p.area > 0]
    return shapely.union_all(parts) if parts else shapely.Polygon()


def snap_outlines(roofs: list[Roof], tolerance: float) -> None:
    """Each roof's outline snapped onto the outlines of the larger ones (corners and edges within
    half the tolerance), so near-coincident edges become one edge of the overlay."""
    lines = []
    for roof in roofs:
        if lines:
            snapped = shapely.snap(roof.shape, shapely.union_all(lines), tolerance / 2)
            roof.shape = polygonal(shapely.make_valid(snapped))
        lines.append(roof.shape.boundary)


def footprint(shapes: list[shapely.Geometry], tolerance: float) -> shapely.Geometry:
    """The union of the roofs with gaps narrower than twice ``tolerance`` closed, and no pinch.

    Closing with mitred joins fills gaps between parts but keeps every corner. Where the outline
    touches itself at a point (a roof part hanging on a corner, a courtyard touching the outline),
    the walls of both sides would use the vertical edge there four times: the wedges at the point
    are filled within PINCH_FILL x tolerance of it.
    """
    union = shapely.union_all(shapes)
    closed = union.buffer(tolerance, join_style="mitre").buffer(-tolerance, join_style="mitre")
    result = polygonal(shapely.union_all([union, closed]))
    for point in pinch_points(result):
        near = shapely.intersection(result, point.buffer(PINCH_FILL * tolerance, cap_style="square"))
        result = polygonal(shapely.union_all([result, near.convex_hull]))
    return result


def pinch_points(shape: shapely.Geometry) -> list[shapely.Point]:
    """Points where the outline of ``shape`` (exteriors and holes of all parts) touches itself."""
    rings = [ring for part in shapely.get_parts(shape) for ring in (part.exterior, *part.interiors)]
    found = []
    for i in range(len(rings)):
        for j in range(i + 1, len(rings)):
            if rings[i].intersects(rings[j]):
                touching = shapely.get_parts(rings[i].intersection(rings[j]))
                found += [p for p in touching if isinstance(p, shapely.Point)]
    return found


def owners(cells: list[shapely.Polygon], roofs: list[Roof], tolerance: float,
           points: np.ndarray | None, band: float) -> list[int]:
    """The roof (position in ``roofs``) each cell belongs to."""
    covered = [-1] * len(cells)
    for k, cell in enumerate(cells):
        inside = cell.representative_point()
        covering = [j for j, r in enumerate(roofs) if r.shape.covers(inside)]
        if len(covering) == 1:
            covered[k] = covering[0]
        elif covering:
            best = best_supported(cell, [roofs[j] for j in covering], points, band)
            heights = [float(roofs[j].height(np.array(inside.coords))[0]) for j in covering]
            covered[k] = covering[int(np.argmax(heights)) if best is None else best]
    # slivers of the overlay take their neighbours' roof, unless they are all there is
    sliver = [2 * c.area / max(c.length, 1e-300) < SLIVER_WIDTH * tolerance for c in cells]
    owner = [-1 if thin else roof for thin, roof in zip(sliver, covered)]
    if all(o < 0 for o in owner):
        owner = covered
    fill_from_neighbours(cells, owner, roofs, points, band)
    return owner


def best_supported(cell: shapely.Polygon, candidates: list[Roof], points: np.ndarray | None,
                   band: float) -> int | None:
    """The position in ``candidates`` of the plane most of the cell's points lie on (within
    ``band``); None where no point lies on any of them."""
    if points is None or not len(points):
        return None
    lo, hi = np.array(cell.bounds[:2]), np.array(cell.bounds[2:])
    near = points[np.all((points[:, :2] >= lo) & (points[:, :2] <= hi), axis=1)]
    near = near[shapely.contains_xy(cell, near[:, 0], near[:, 1])]
    if not len(near):
        return None
    support = [int(np.sum(np.abs(near[:, 2] - r.height(near[:, :2])) * r.normal[2] <= band)) for r in candidates]
    return int(np.argmax(support)) if max(support) > 0 else None


def fill_from_neighbours(cells: list[shapely.Polygon], owner: list[int], roofs: list[Roof],
                         points: np.ndarray | None, band: float) -> None:
    """Cells without a roof yet (closed gaps, slivers) take a neighbouring cell's roof: the one
    their own points lie on, else the one across the longest shared side."""
    tree = shapely.STRtree(cells)
    shared: dict[int, dict[int, float]] = {}
    for k, cell in enumerate(cells):
        if owner[k] < 0:
            shared[k] = {}
            for j in tree.query(cell, predicate="intersects").tolist():
                length = cell.boundary.intersection(cells[j].boundary).length if j != k else 0.0
                if length > 0:
                    shared[k][j] = length
    progress = True
    while progress:
        progress = False
        for k in (k for k in shared if owner[k] < 0):
            sides: dict[int, float] = {}
            for j, length in shared[k].items():
                if owner[j] >= 0:
                    sides[owner[j]] = sides.get(owner[j], 0.0) + length
            if sides:
                ids = sorted(sides, key=lambda j: -sides[j])
                best = best_supported(cells[k], [roofs[j] for j in ids], points, band)
                owner[k] = ids[0 if best is None else best]
                progress = True


def regions(cells: list[shapely.Polygon], owner: list[int]) -> list[tuple[int, shapely.Polygon]]:
    """(roof, polygon) per connected region of cells with one roof, counter-clockwise."""
    result = []
    for roof in sorted(set(owner) - {-1}):
        union = shapely.union_all([c for c, o in zip(cells, owner) if o == roof])
        for part in shapely.get_parts(union):
            if isinstance(part, shapely.Polygon) and part.area > 0:
                result.append((roof, orient(part, 1.0)))
    return result
