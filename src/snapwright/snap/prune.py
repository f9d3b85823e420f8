"""Pruning false matches (thesis section 5.5.1, "Local pruning" and "Global pruning").

The matches form a graph G whose nodes are the polygons' vertices (node v) and edges (node V + e).
Local pruning looks at one node's matches into one polygon. Global pruning looks at chains of
matches, which the optimizer will pull to one place: (1) a chain that runs from one polygon's
element to another element of the same polygon would collapse that polygon (a cycle with exactly
one constraint edge in the extended graph G_e, Figures 5.4-5.6); (2) elements that a chain joins
without a direct match are checked geometrically by projecting them onto the intersection line of
their planes: a polygon that flips over or self-intersects there rejects the match (Figure 5.8).
Both global tests visit the longest matches first, the likeliest to be false, and drop them at once
so that shorter ones are judged on the graph without them.

Beyond the thesis: (3) vertices of parallel planes that a chain of vertex-vertex matches joins
(they will coincide) meet only by tilting a polygon, so such an induced match is rejected where the
planes stand further apart than the vertex's adaptive radius r(p) (the thesis' test has no
intersection line to project onto there); (4) a vertex-face match, which the thesis leaves out of
G, pulls the vertices chained to its vertex onto the face's plane: it is rejected where one of them
lies on such a parallel plane, or stands further from the line where its own plane meets the
face's than its r(p) (the feasibility 5.5.1 asks of a vertex-vertex match's ends: a dormer's apex
past the main ridge, on the far roof's plane, pulling the corner of the hole it stands in up to
the ridge). A chain through an edge only puts a vertex somewhere on that edge, so it says nothing
about where on a plane its ends land.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from snapwright.geometry import signed_area
from snapwright.snap.search import Matches, boundary_distances, edge_edge_matches, intersection_lines, line_distance
from snapwright.snap.soup import Soup

COLLAPSE = 0.1   # an induced match shrinking an edge below this fraction of its length collapses it


def local_prune(soup: Soup, matches: Matches, positions: np.ndarray) -> tuple[Matches, dict[str, int]]:
    """One match per (vertex, other polygon) for vertex-vertex; for vertex-edge, only the closest
    edge and its neighbours, and none into a polygon the vertex already has a vertex match in."""
    vv = matches.vv
    length = np.linalg.norm(positions[vv[:, 0]] - positions[vv[:, 1]], axis=1)
    keep = np.ones(len(vv), dtype=bool)
    for side in (0, 1):
        own, other = vv[:, side], vv[:, 1 - side]
        best: dict[tuple[int, int], int] = {}
        for index in np.argsort(length, kind="stable"):
            key = (int(own[index]), int(soup.polygon[other[index]]))
            if key in best:
                keep[index] = False
            else:
                best[key] = index
    pruned_vv = int(np.sum(~keep))
    vv = vv[keep]

    ve = matches.ve
    with_vertex_match = set(zip(vv[:, 0].tolist(), soup.polygon[vv[:, 1]].tolist()))
    with_vertex_match |= set(zip(vv[:, 1].tolist(), soup.polygon[vv[:, 0]].tolist()))
    distance = vertex_edge_distance(soup, positions, ve)
    keep = np.ones(len(ve), dtype=bool)
    closest: dict[tuple[int, int], int] = {}
    for index in np.argsort(distance, kind="stable"):
        vertex, edge = int(ve[index, 0]), int(ve[index, 1])
        key = (vertex, int(soup.polygon[edge]))
        if key in with_vertex_match:
            keep[index] = False
        elif key in closest:
            nearest = closest[key]
            keep[index] = edge in (int(soup.succ[nearest]), int(soup.pred[nearest]))
        else:
            closest[key] = edge
    return (Matches(vv, ve[keep], matches.vf, matches.ee),
            {"local vertex-vertex": pruned_vv, "local vertex-edge": int(np.sum(~keep))})


def vertex_edge_distance(soup: Soup, positions: np.ndarray, ve: np.ndarray) -> np.ndarray:
    a, b = positions[ve[:, 1]], positions[soup.succ[ve[:, 1]]]
    direction = (b - a) / np.maximum(np.linalg.norm(b - a, axis=1, keepdims=True), 1e-300)
    offset = positions[ve[:, 0]] - a
    return np.linalg.norm(offset - np.einsum("ij,ij->i", offset, direction)[:, None] * direction, axis=1)


class MatchGraph:
    """The matching graph G over vertex and edge nodes; matches can be removed one by one."""

    def __init__(self, soup: Soup, matches: Matches) -> None:
        self.soup = soup
        self.vertex_count = soup.vertex_count
        self.adjacent: dict[int, set[int]] = {}
        for a, b in matches.vv.tolist():
            self.add(a, b)
        for v, e in matches.ve.tolist():
            self.add(v, self.vertex_count + e)
        for e, f in matches.ee.tolist():
            self.add(self.vertex_count + e, self.vertex_count + f)

    def add(self, a: int, b: int) -> None:
        self.adjacent.setdefault(a, set()).add(b)
        self.adjacent.setdefault(b, set()).add(a)

    def remove(self, a: int, b: int) -> None:
        self.adjacent[a].discard(b)
        self.adjacent[b].discard(a)

    def polygon(self, node: int) -> int:
        return int(self.soup.polygon[node if node < self.vertex_count else node - self.vertex_count])

    def reachable(self, start: int, barred: int, vertices_only: bool = False) -> set[int]:
        """Nodes reachable from ``start`` over matches without passing ``barred`` (start excluded);
        with ``vertices_only``, over vertex-vertex matches only: the vertices that will coincide."""
        seen = {start, barred}
        queue = deque([start])
        while queue:
            node = queue.popleft()
            for other in self.adjacent.get(node, ()):
                if vertices_only and other >= self.vertex_count:
                    continue
                if other not in seen:
                    seen.add(other)
                    queue.append(other)
        return seen - {start, barred}

    def constrained(self, a: int, b: int) -> bool:
        """Is (a, b) a constraint edge: two different elements of one polygon, not a vertex and
        one of its own edges?"""
        if a == b or self.polygon(a) != self.polygon(b):
            return False
        v = self.vertex_count
        if a >= v > b:
            a, b = b, a
        if a < v <= b:   # vertex a, edge b - v
            edge = b - v
            return edge != a and int(self.soup.succ[edge]) != a
        return True


def global_prune(soup: Soup, matches: Matches, positions: np.ndarray,
                 only: np.ndarray | None = None, reach: np.ndarray | None = None) -> tuple[Matches, dict[str, int]]:
    """Drop vertex-vertex, vertex-edge and vertex-face matches that would collapse, fold or tilt a polygon.

    ``only`` (V,) bool judges just the matches with an element there (a local re-snap); the
    others still take part in every chain. ``reach`` (V,) is the adaptive radius r(p) of every
    vertex (default: half its distance to its polygon's boundary).
    """
    ee = edge_edge_matches(soup, matches.vv, matches.ve)
    graph = MatchGraph(soup, Matches(matches.vv, matches.ve, matches.vf, ee))
    v = soup.vertex_count
    candidates = [(int(a), int(b)) for a, b in matches.vv] + [(int(p), v + int(e)) for p, e in matches.ve]
    lengths = np.r_[np.linalg.norm(positions[matches.vv[:, 0]] - positions[matches.vv[:, 1]], axis=1),
                    vertex_edge_distance(soup, positions, matches.ve)]
    order = np.argsort(-lengths, kind="stable")
    if only is not None:
        judged = np.r_[only[matches.vv].any(axis=1) if len(matches.vv) else np.zeros(0, bool),
                       (only[matches.ve[:, 0]] | only[matches.ve[:, 1]]) if len(matches.ve) else np.zeros(0, bool)]
        order = order[judged[order]]
    dropped: set[tuple[int, int]] = set()

    for index in order:
        a, b = candidates[index]
        if _closes_constraint_cycle(graph, a, b):
            graph.remove(a, b)
            dropped.add((a, b))
    cycles = len(dropped)

    direct = {frozenset(c) for c in candidates} | {frozenset(map(int, pair)) for pair in ee + v}
    checker = _DegeneracyCheck(soup, positions, boundary_distances(soup) / 2 if reach is None else reach)
    for index in order:
        a, b = candidates[index]
        if (a, b) in dropped:
            continue
        if _induces_degeneracy(graph, checker, direct, a, b):
            graph.remove(a, b)
            dropped.add((a, b))
    induced = len(dropped) - cycles

    keep_vf = np.ones(len(matches.vf), dtype=bool)
    for index, (vertex, face) in enumerate(matches.vf.tolist()):
        if only is None or only[vertex]:
            keep_vf[index] = not _face_match_degenerates(graph, checker, vertex, face)

    keep_vv = np.array([(int(a), int(b)) not in dropped for a, b in matches.vv], dtype=bool)
    keep_ve = np.array([(int(p), v + int(e)) not in dropped for p, e in matches.ve], dtype=bool)
    vv, ve = matches.vv[keep_vv], matches.ve[keep_ve]
    return (Matches(vv, ve, matches.vf[keep_vf], edge_edge_matches(soup, vv, ve)),
            {"global cycle": cycles, "global induced": induced, "global vertex-face": int(np.sum(~keep_vf))})


def _closes_constraint_cycle(graph: MatchGraph, a: int, b: int) -> bool:
    """Is match (a, b) part of a cycle: a -> matches -> x, constraint (x, y), y -> matches -> b,
    with at least one match on either side?"""
    graph.remove(a, b)
    try:
        from_a = graph.reachable(a, b)
        if not from_a:
            return False
        from_b = graph.reachable(b, a)
        by_polygon: dict[int, list[int]] = {}
        for node in from_a:
            by_polygon.setdefault(graph.polygon(node), []).append(node)
        return any(graph.constrained(x, y) for x in from_b for y in by_polygon.get(graph.polygon(x), ()))
    finally:
        graph.add(a, b)


def _induces_degeneracy(graph: MatchGraph, checker: "_DegeneracyCheck", direct: set, a: int, b: int) -> bool:
    """Do elements that match (a, b) joins indirectly fold a polygon when pulled together, or
    tilt one where vertex-vertex matches alone join them (those vertices will coincide)?"""
    graph.remove(a, b)
    try:
        side_a = graph.reachable(a, b) | {a}
        side_b = graph.reachable(b, a) | {b}
        vertices = a < graph.vertex_count and b < graph.vertex_count
        together_a = graph.reachable(a, b, vertices_only=True) | {a} if vertices else set()
        together_b = graph.reachable(b, a, vertices_only=True) | {b} if vertices else set()
    finally:
        graph.add(a, b)
    for x in side_a:
        for y in side_b:
            if x == y or frozenset((x, y)) in direct:
                continue
            px, py = graph.polygon(x), graph.polygon(y)
            if px == py:
                continue   # same-polygon chains are the cycle test's and local pruning's business
            if checker.degenerates(x, px, py) or checker.degenerates(y, py, px):
                return True
            if x in together_a and y in together_b and (checker.tilts(x, px, py) or checker.tilts(y, py, px)):
                return True
    return False


def _face_match_degenerates(graph: MatchGraph, checker: "_DegeneracyCheck", vertex: int, face: int) -> bool:
    """Does vertex-face match (vertex, face) pull a vertex that will coincide with ``vertex`` onto
    the face's plane from further than that vertex may move: off a parallel plane (a tilt), or
    from beyond its r(p) of the line its own plane meets the face's plane in? (A vertex-edge
    match puts a vertex somewhere on an edge, so only vertex-vertex chains say what lands on the
    plane. Within r(p) nothing is checked: on welded models of real data such moves shorten
    edges of a few cm without folding anything.)"""
    for node in graph.reachable(vertex, vertex, vertices_only=True):
        polygon = graph.polygon(node)
        if polygon != face and (checker.tilts(node, polygon, face) or checker.strays(node, polygon, face)):
            return True
    return False


class _DegeneracyCheck:
    """Would moving an element of one polygon onto its plane's line with another polygon fold it?"""

    def __init__(self, soup: Soup, positions: np.ndarray, reach: np.ndarray) -> None:
        self.soup = soup
        self.positions = positions
        self.reach = reach
        self.cache: dict[tuple[int, int], bool] = {}

    def degenerates(self, node: int, polygon: int, other: int) -> bool:
        key = (node, other)
        if key not in self.cache:
            self.cache[key] = self._degenerates(node, polygon, other)
        return self.cache[key]

    def tilts(self, node: int, polygon: int, other: int) -> bool:
        """Can the element meet the other polygon's plane only by tilting one of them? So it is
        for parallel planes further apart than the element may move (its r(p)): the two sides
        of a chimney, a balcony's front and the facade behind it. Nearer ones merge (coplanar
        neighbours) or already touch (a welded model)."""
        soup = self.soup
        if not intersection_lines(soup, np.array([polygon]), np.array([other]))[2][0]:
            return False
        moved = self._vertices(node)
        gap = np.abs(self.positions[moved] @ soup.normals()[other] - soup.offsets()[other])
        return bool(np.any(gap > self.reach[moved]))

    def strays(self, node: int, polygon: int, other: int) -> bool:
        """Does the element stand further from the line where its plane meets the other polygon's
        than it may move (its r(p))? Parallel planes have no such line (see tilts())."""
        point, direction, parallel = intersection_lines(self.soup, np.array([polygon]), np.array([other]))
        if parallel[0]:
            return False
        moved = self._vertices(node)
        distance = line_distance(self.positions[moved], point, direction)
        return bool(np.any(distance > self.reach[moved]))

    def _vertices(self, node: int) -> list[int]:
        """The vertex, or the two ends of the edge, that a node of the graph stands for."""
        v = self.soup.vertex_count
        return [node] if node < v else [node - v, int(self.soup.succ[node - v])]

    def _degenerates(self, node: int, polygon: int, other: int) -> bool:
        soup = self.soup
        point, direction, parallel = intersection_lines(soup, np.array([polygon]), np.array([other]))
        if parallel[0]:
            return False   # coplanar neighbours merge; parallel ones are for tilts()
        moved = self._vertices(node)
        origin = soup.to_frame(polygon, point)[0]
        along = soup.to_frame(polygon, point + direction)[0] - origin
        along /= max(np.linalg.norm(along), 1e-300)
        xy = soup.xy.copy()
        offsets = xy[moved] - origin
        xy[moved] = origin + (offsets @ along)[:, None] * along
        before = soup.shape(polygon)
        after = soup.shape(polygon, xy)
        if not after.is_valid or after.area <= 1e-12 * max(before.area, 1e-300):
            return True
        # an edge pulled to (nearly) nothing is a collapse even where the ring stays simple
        touched = np.unique(np.r_[moved, soup.pred[moved]])
        old = np.linalg.norm(soup.xy[soup.succ[touched]] - soup.xy[touched], axis=1)
        new = np.linalg.norm(xy[soup.succ[touched]] - xy[touched], axis=1)
        if np.any(new < COLLAPSE * old):
            return True
        ring = soup.rings_of(polygon)[0]
        return signed_area(xy[ring]) * signed_area(soup.xy[ring]) <= 0
