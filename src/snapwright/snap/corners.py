"""Corners phase 1 straightened away, found from the snap's matches and given back before it runs again.

Straightening can run one straight edge past a short side of its neighbour: a dormer's roof, whose
valley turns into the short back edge along the dormer's rear gable, gets one edge from the valley
to the ridge. The main roof's edge along the valley and the gable's back edge then go round that
one edge: they meet at a corner the dormer's roof does not have. One straight edge cannot run along
both creases, so the snap closes the gaps by turning the least certain plane, the gable, into the
main roof's plane (on the dormer house, seeds 4 and 6, the gable ended up 50 degrees off its points
and the dormer's roofs turned by 2 degrees). With a corner where the two neighbours meet, the edge
follows both creases. Snapping's search and optimization (thesis 5.5) keep the topology of the
soup; giving back a cut corner is beyond the thesis.
"""

from __future__ import annotations

import numpy as np
import shapely

from snapwright.geometry import connected_labels
from snapwright.model import PlanarPolygon
from snapwright.snap.search import PARALLEL_SINE, Matches
from snapwright.snap.soup import Soup, cross


def missed_corners(soup: Soup, matches: Matches, r_max: float) -> list[tuple[int, np.ndarray]]:
    """(edge e, the corner's position) of every edge that must turn.

    Vertices tied by vertex-vertex matches meet at one point. Edge e of polygon P runs from a to
    b; two other polygons go round it: an edge of A from a's point to a point c, an edge of B from
    c to b's point (c not at a vertex of P's own, and no polygon's edge running from a's point to
    b's point: a crease along the whole edge). The corner is the point where the planes of P, A
    and B meet, where P's creases with A and with B cross. The edge turns there when the creases
    differ by more than PARALLEL_SINE in angle and the corner lies inside the edge, nearer c than
    a or b, and within ``r_max`` / 2 of the edge: the part from a to c lies along one crease, the
    part from c to b along the other. (Going round any one of the three edges, the other two make
    the same detour; only the edge that lost the corner has it in its middle. ``r_max`` / 2 is
    how far a snap closing the gap from both sides moves the edge at most; a corner further out
    is not one it could have closed onto: on a city3d roof (building_5) one stood 0.83 r_max out
    of a plane facing down, and giving it back doubled the points' distance to the model.) The
    planes are those the polygons are held near (their reference), not where the snap left them:
    the snap made the two creases one by turning a plane.
    """
    point = connected_labels(soup.vertex_count, matches.vv)
    positions = soup.positions()
    count = int(point.max()) + 1 if len(point) else 0
    members = np.split(np.argsort(point, kind="stable"), np.cumsum(np.bincount(point, minlength=count))[:-1])
    where = np.array([positions[m].mean(axis=0) for m in members]).reshape(-1, 3)
    # per point, the points one edge away and the polygon of that edge
    around: list[list[tuple[int, int]]] = [[] for _ in range(count)]
    for start in range(soup.vertex_count):
        first, second, polygon = int(point[start]), int(point[soup.succ[start]]), int(soup.polygon[start])
        if first != second:
            around[first].append((second, polygon))
            around[second].append((first, polygon))
    own = [set() for _ in range(soup.polygon_count)]   # the points at each polygon's vertices
    for vertex, polygon in enumerate(soup.polygon):
        own[polygon].add(int(point[vertex]))
    held = np.isfinite(soup.reference[:, 0])
    planes = np.where(held[:, None], soup.reference, np.column_stack([soup.normals(), soup.offsets()]))
    found = []
    for e in range(soup.vertex_count):
        a, b, polygon = int(point[e]), int(point[soup.succ[e]]), int(soup.polygon[e])
        if any(end == b and other != polygon for end, other in around[a]):
            continue   # another polygon's edge runs along the whole edge: a crease of its own
        detours = {(c, first, second) for c, first in around[a] if first != polygon and c not in (a, b)
                   and c not in own[polygon]
                   for end, second in around[c] if end == b and second not in (polygon, first)}
        for c, first, second in sorted(detours):
            corner = _corner(planes[[polygon, first, second]])
            if corner is None:
                continue
            t = _along(corner, where[a], where[b])
            distance = np.linalg.norm(corner - where[[a, b, c]], axis=1)
            if 0 < t < 1 and distance[2] < distance[:2].min() and \
                    np.linalg.norm(corner - where[a] - t * (where[b] - where[a])) <= r_max / 2:
                found.append((e, corner))
                break
    return found


def _along(point: np.ndarray, start: np.ndarray, end: np.ndarray) -> float:
    """Where ``point``'s foot on the line from ``start`` to ``end`` lies (0 at start, 1 at end)."""
    along = end - start
    return float((point - start) @ along / max(float(along @ along), 1e-300))


def _corner(planes: np.ndarray) -> np.ndarray | None:
    """The point where three planes (rows n, d) meet when the first one's creases with the other
    two are lines at an angle; None otherwise."""
    own, first, second = planes[:, :3]
    lines = cross(own, np.array([first, second]))
    lengths = np.linalg.norm(lines, axis=1)
    if np.any(lengths < PARALLEL_SINE):
        return None
    if np.linalg.norm(cross(lines[0], lines[1])) / (lengths[0] * lengths[1]) <= PARALLEL_SINE:
        return None
    return np.linalg.solve(planes[:, :3], planes[:, 3])


def with_corners(polygons: list[PlanarPolygon],
                 corners: list[tuple[int, np.ndarray]]) -> tuple[list[PlanarPolygon], int]:
    """``polygons`` with a corner inserted into edge e for every (e, point) of ``corners``, edges
    numbered as in ``Soup.from_polygons(polygons)``: the point projected onto e's plane, or onto e
    itself where that would make the ring invalid (the polygon is kept as it is where neither is
    valid); also how many corners went in."""
    soup = Soup.from_polygons(polygons)
    positions = soup.positions()
    inserted: dict[int, list[tuple[float, np.ndarray]]] = {}
    for e, corner in corners:
        t = _along(corner, positions[e], positions[soup.succ[e]])
        if 0 < t < 1:
            inserted.setdefault(int(e), []).append((t, corner))
    result, count = list(polygons), 0
    for polygon in np.unique(soup.polygon[list(inserted)]).tolist():
        original = polygons[polygon]
        for onto_edge in (False, True):
            rings = []
            for ring in soup.rings_of(polygon):
                corners_3d = []
                for vertex in ring:
                    corners_3d.append(positions[vertex])
                    start, end = positions[vertex], positions[soup.succ[vertex]]
                    for t, corner in sorted(inserted.get(int(vertex), []), key=lambda item: item[0]):
                        corners_3d.append(start + t * (end - start) if onto_edge else corner)
                rings.append(original.plane.to_2d(np.array(corners_3d)))
            candidate = PlanarPolygon(original.plane, rings[0], rings[1:], original.segment, original.label)
            if shapely.is_valid(candidate.shape):
                result[polygon] = candidate
                count += sum(len(at) for e, at in inserted.items() if soup.polygon[e] == polygon)
                break
    return result, count
