"""Adjacency search: which vertices, edges and faces of different polygons should meet.

Thesis section 5.5.1 ("Robust search for adjacencies"). Every vertex p gets the adaptive radius
r(p) = min(r_max, d_boundary(p) / 2), where d_boundary is its distance to its own polygon's
boundary without its incident edges, so that matching within r(p) can neither fold nor collapse
its polygon; and the extended radius r_c(p) = max(r(p), min(d_c, r_max)), d_c the distance to the
closest vertex of another polygon, so that every vertex keeps a partner when one is within r_max
(pruning removes what that breaks). Two elements only match when both could reach the
intersection line of their supporting planes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from scipy.spatial import cKDTree

from snapwright.snap.soup import Soup, cross

PARALLEL_SINE = np.sin(np.radians(2.0))   # planes closer than this in angle have no stable intersection line
MAX_EDGE_SAMPLES = 256    # per edge: keeps an absurdly small r_max from exhausting memory
BLOCK_PAIRS = 1 << 20     # element pairs a vectorized search holds at once (bounds its memory)


@dataclass
class Matches:
    """Pairs of polygon elements that should coincide, as index arrays (each row one match).

    vv: (K, 2) vertex, vertex.  ve: (K, 2) vertex, edge (named by its start vertex).
    vf: (K, 2) vertex, polygon.  ee: (K, 2) edge, edge (derived; for pruning only).
    """

    vv: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    ve: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    vf: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    ee: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))

    def counts(self) -> dict[str, int]:
        return {"vertex-vertex": len(self.vv), "vertex-edge": len(self.ve),
                "vertex-face": len(self.vf), "edge-edge": len(self.ee)}

    def __or__(self, other: "Matches") -> "Matches":
        def union(a, b, symmetric=False):
            both = np.concatenate([a, b])
            if symmetric:
                both = np.sort(both, axis=1)
            return unique_rows(both)
        return Matches(union(self.vv, other.vv, True), union(self.ve, other.ve), union(self.vf, other.vf),
                       union(self.ee, other.ee, True))

    def touching(self, soup, vertices: np.ndarray) -> "Matches":
        """The matches with an element at ``vertices`` ((V,) bool; an edge counts by either end)."""
        edge_hit = vertices | vertices[soup.succ]
        return Matches(self.vv[vertices[self.vv].any(axis=1)],
                       self.ve[vertices[self.ve[:, 0]] | edge_hit[self.ve[:, 1]]],
                       self.vf[vertices[self.vf[:, 0]]], np.zeros((0, 2), np.int64))

    def apart_from(self, soup, vertices: np.ndarray) -> "Matches":
        """The matches with no element at ``vertices`` ((V,) bool; an edge counts by either end)."""
        edge_hit = vertices | vertices[soup.succ]
        return Matches(self.vv[~vertices[self.vv].any(axis=1)],
                       self.ve[~(vertices[self.ve[:, 0]] | edge_hit[self.ve[:, 1]])],
                       self.vf[~vertices[self.vf[:, 0]]], np.zeros((0, 2), np.int64))

    def row_polygons(self, soup) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The two polygons of every vv, ve and vf row ((K, 2) each; an edge is its polygon's)."""
        return (soup.polygon[self.vv], soup.polygon[self.ve],
                np.column_stack([soup.polygon[self.vf[:, 0]], self.vf[:, 1]]))

    def polygon_pairs(self, soup) -> np.ndarray:
        """(K, 2) the distinct pairs (low, high) of different polygons that a match ties."""
        pairs = np.sort(np.concatenate(self.row_polygons(soup)), axis=1)
        return unique_rows(pairs[pairs[:, 0] != pairs[:, 1]])

    def split(self, soup, polygons: np.ndarray) -> tuple["Matches", "Matches"]:
        """(the matches with every element in ``polygons`` ((P,) bool), the others)."""
        inside = [polygons[rows].all(axis=1) for rows in self.row_polygons(soup)]
        empty = np.zeros((0, 2), np.int64)
        return (Matches(*(a[keep] for a, keep in zip((self.vv, self.ve, self.vf), inside)), empty),
                Matches(*(a[~keep] for a, keep in zip((self.vv, self.ve, self.vf), inside)), empty))

    def renumbered(self, vertices: np.ndarray, polygons: np.ndarray) -> "Matches":
        """The matches with vertex (and edge) v named vertices[v] and face f polygons[f]."""
        return Matches(vertices[self.vv], vertices[self.ve],
                       np.column_stack([vertices[self.vf[:, 0]], polygons[self.vf[:, 1]]]).reshape(-1, 2),
                       vertices[self.ee])

    def without_vertices(self, soup, vertices: np.ndarray) -> tuple["Matches", int]:
        """These matches less every one involving the given vertices or their edges."""
        vertices = np.asarray(vertices, dtype=np.int64)
        edges = np.r_[vertices, soup.pred[vertices]]
        keep_vv = ~np.isin(self.vv, vertices).any(axis=1)
        keep_ve = ~(np.isin(self.ve[:, 0], vertices) | np.isin(self.ve[:, 1], edges))
        keep_vf = ~np.isin(self.vf[:, 0], vertices)
        count = int(np.sum(~keep_vv) + np.sum(~keep_ve) + np.sum(~keep_vf))
        kept = Matches(self.vv[keep_vv], self.ve[keep_ve], self.vf[keep_vf], self.ee)
        return kept, count

    def key(self) -> tuple:
        """A hashable summary: equal keys mean the same adjacency."""
        return tuple(tuple(map(tuple, np.sort(a, axis=1) if a is self.vv else a)) for a in (self.vv, self.ve, self.vf))


def boundary_distances(soup: Soup, polygons: np.ndarray | None = None) -> np.ndarray:
    """(V,) distance of every vertex to its polygon's boundary without its two incident edges
    (only for the vertices of ``polygons`` when given; the others get infinity)."""
    result = np.full(soup.vertex_count, np.inf)
    order = np.argsort(soup.polygon, kind="stable")
    bounds = np.searchsorted(soup.polygon[order], np.arange(soup.polygon_count + 1))
    polygons = np.arange(soup.polygon_count) if polygons is None else np.asarray(polygons, dtype=np.int64)
    polygons = polygons[bounds[polygons + 1] > bounds[polygons]]
    squares = (bounds[polygons + 1] - bounds[polygons]) ** 2
    # every (vertex, edge) pair within a polygon, for blocks of polygons at once
    block_of = np.cumsum(squares) // BLOCK_PAIRS
    for block in np.unique(block_of):
        mine = polygons[block_of == block]
        first, count = bounds[mine], bounds[mine + 1] - bounds[mine]
        pairs = count * count
        sizes = np.repeat(count, count)                    # each vertex's run: one pair per edge
        owner = np.repeat(np.arange(len(mine)), pairs)
        local = np.arange(int(pairs.sum())) - np.repeat(np.cumsum(pairs) - pairs, pairs)
        vertex = order[first[owner] + local // count[owner]]
        edge = order[first[owner] + local % count[owner]]
        d = _point_segment_distances(soup.xy[vertex], soup.xy[edge], soup.xy[soup.succ[edge]])
        d[(edge == vertex) | (soup.succ[edge] == vertex)] = np.inf
        runs = np.cumsum(sizes) - sizes
        result[vertex[runs]] = np.minimum.reduceat(d, runs)
    return result


def _point_segment_distances(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances of points p to segments a-b, row by row (any dimension)."""
    ab = b - a
    length2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / length2, 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=-1)


def intersection_lines(soup: Soup, first: np.ndarray, second: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For polygon pairs: a point on, and the unit direction of, the line where their planes meet.

    Returns (points (K, 3), directions (K, 3), parallel (K,) bool); parallel pairs get NaN lines.
    """
    normals, offsets = soup.normals(), soup.offsets()
    n1, n2 = normals[first], normals[second]
    d1, d2 = offsets[first], offsets[second]
    t = cross(n1, n2)
    sine = np.linalg.norm(t, axis=1)
    parallel = sine < PARALLEL_SINE
    safe = np.where(parallel, 1.0, sine)
    points = (d1[:, None] * cross(n2, t) + d2[:, None] * cross(t, n1)) / (safe ** 2)[:, None]
    directions = t / safe[:, None]
    points[parallel] = np.nan
    directions[parallel] = np.nan
    return points, directions, parallel


def line_distance(points: np.ndarray, line_points: np.ndarray, line_directions: np.ndarray) -> np.ndarray:
    """Distances of (K, 3) points to lines through line_points along unit line_directions."""
    return np.linalg.norm(cross(points - line_points, line_directions), axis=1)


def _plane_distance(soup: Soup, polygons: np.ndarray, points: np.ndarray) -> np.ndarray:
    return np.abs(np.einsum("ij,ij->i", soup.normals()[polygons], points) - soup.offsets()[polygons])


def _feasible(soup: Soup, positions: np.ndarray, first: np.ndarray, second: np.ndarray,
              poly1: np.ndarray, poly2: np.ndarray, reach1: np.ndarray, reach2: np.ndarray) -> np.ndarray:
    """Can points ``first`` (of poly1) and ``second`` (of poly2) both reach the planes' common line?

    For (nearly) parallel planes the line is replaced by the other polygon's plane.
    """
    line_points, line_directions, parallel = intersection_lines(soup, poly1, poly2)
    ok = np.empty(len(first), dtype=bool)
    crossing = ~parallel
    ok[crossing] = ((line_distance(first[crossing], line_points[crossing], line_directions[crossing]) <= reach1[crossing])
                    & (line_distance(second[crossing], line_points[crossing], line_directions[crossing]) <= reach2[crossing]))
    ok[parallel] = ((_plane_distance(soup, poly2[parallel], first[parallel]) <= reach1[parallel])
                    & (_plane_distance(soup, poly1[parallel], second[parallel]) <= reach2[parallel])
                    & same_side(soup, poly1[parallel], poly2[parallel]))
    return ok


def same_side(soup: Soup, first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """False for polygons facing opposite ways on parallel planes: the two sides of a thin part,
    which must never be pulled onto each other."""
    return np.einsum("ij,ij->i", soup.normals()[first], soup.normals()[second]) > -np.cos(np.arcsin(PARALLEL_SINE))


@dataclass(frozen=True)
class Radii:
    r: np.ndarray          # (V,) adaptive search radius
    extended: np.ndarray   # (V,) extended radius r_c


def close_pairs(soup: Soup, positions: np.ndarray, r_max: float, tree: cKDTree | None = None) -> np.ndarray:
    """(K, 2) vertex pairs of different polygons within r_max of each other."""
    pairs = (tree or cKDTree(positions)).query_pairs(r_max, output_type="ndarray").reshape(-1, 2)
    return pairs[soup.polygon[pairs[:, 0]] != soup.polygon[pairs[:, 1]]]


def search_radii(soup: Soup, positions: np.ndarray, r_max: float, pairs: np.ndarray | None = None,
                 polygons: np.ndarray | None = None) -> Radii:
    """The radii; ``pairs`` are :func:`close_pairs` when the caller has them already."""
    r = np.minimum(r_max, boundary_distances(soup, polygons) / 2)
    pairs = close_pairs(soup, positions, r_max) if pairs is None else pairs
    closest = np.full(soup.vertex_count, np.inf)
    if len(pairs):
        lengths = np.linalg.norm(positions[pairs[:, 0]] - positions[pairs[:, 1]], axis=1)
        np.minimum.at(closest, pairs[:, 0], lengths)
        np.minimum.at(closest, pairs[:, 1], lengths)
    return Radii(r, np.maximum(r, np.minimum(closest, r_max)))


def polygon_boxes(soup: Soup, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(P, 3) lowest and (P, 3) highest corner of every polygon's axis-aligned box."""
    lo = np.full((soup.polygon_count, 3), np.inf)
    hi = np.full((soup.polygon_count, 3), -np.inf)
    if soup.vertex_count:
        # sorted by polygon, one reduceat per bound (ufunc.at costs ten times more)
        order = np.argsort(soup.polygon, kind="stable")
        owner = soup.polygon[order]
        starts = np.flatnonzero(np.concatenate([[True], owner[1:] != owner[:-1]]))
        lo[owner[starts]] = np.minimum.reduceat(positions[order], starts)
        hi[owner[starts]] = np.maximum.reduceat(positions[order], starts)
    return lo, hi


def polygons_in_reach(soup: Soup, positions: np.ndarray, active: np.ndarray, r_max: float) -> np.ndarray:
    """The polygons a search around ``active`` (V,) bool can find partners in (ascending).

    Every partner of an active element lies within r_max of it, and the extended radius of that
    partner looks r_max further: only polygons whose box comes within 2 r_max of the active
    vertices' box matter (a box, so that long edges count).
    """
    reach = positions[active]
    if not len(reach):
        return np.zeros(0, np.int64)
    lo, hi = polygon_boxes(soup, positions)
    low, high = reach.min(axis=0) - 2 * r_max, reach.max(axis=0) + 2 * r_max
    return np.flatnonzero(np.all((hi >= low) & (lo <= high), axis=1))


def find_matches(soup: Soup, r_max: float, active: np.ndarray | None = None) -> tuple[Matches, Radii]:
    """All vertex-vertex, vertex-edge and vertex-face matches (before pruning), and the radii.

    ``active`` (V,) bool restricts the search to matches with at least one active vertex or edge
    (the re-snap after an edit); None searches everywhere.
    """
    positions = soup.positions()
    tree = cKDTree(positions)
    involved = None if active is None else polygons_in_reach(soup, positions, active, r_max)
    pairs = close_pairs(soup, positions, r_max, tree)
    radii = search_radii(soup, positions, r_max, pairs, involved)
    vv = _vertex_vertex(soup, positions, radii, pairs, active)
    ve = _vertex_edge(soup, positions, radii, r_max, active, involved)
    vf = _vertex_face(soup, positions, radii, r_max, vv, ve, active, involved)
    return Matches(vv, ve, vf), radii


def _vertex_vertex(soup, positions, radii, pairs, active) -> np.ndarray:
    if active is not None:
        pairs = pairs[active[pairs[:, 0]] | active[pairs[:, 1]]]
    a, b = pairs[:, 0], pairs[:, 1]
    length = np.linalg.norm(positions[a] - positions[b], axis=1)
    mutual = length <= np.minimum(radii.extended[a], radii.extended[b])
    pairs, a, b = pairs[mutual], a[mutual], b[mutual]
    ok = _feasible(soup, positions, positions[a], positions[b], soup.polygon[a], soup.polygon[b],
                   radii.extended[a], radii.extended[b])
    return pairs[ok]


def _edge_samples(soup: Soup, positions: np.ndarray, spacing: float,
                  edges: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Points along every edge (or those given) no further than ``spacing`` apart, and the edge of each."""
    edges = np.arange(soup.vertex_count) if edges is None else edges
    start, end = positions[edges], positions[soup.succ[edges]]
    steps = np.ceil(np.linalg.norm(end - start, axis=1) / spacing)
    counts = np.clip(steps, 1, MAX_EDGE_SAMPLES).astype(np.int64) + 1
    local = np.repeat(np.arange(len(start)), counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    t = (np.arange(len(local)) - first) / (counts[local] - 1)
    return start[local] + t[:, None] * (end[local] - start[local]), edges[local]


def _vertex_edge(soup, positions, radii, r_max, active, involved=None) -> np.ndarray:
    if soup.vertex_count == 0:
        return np.zeros((0, 2), np.int64)
    edges = None if involved is None else np.flatnonzero(np.isin(soup.polygon, involved))
    samples, sample_edge = _edge_samples(soup, positions, r_max, edges)
    queried = np.arange(soup.vertex_count) if involved is None else edges
    # a point within r_max of a segment lies within r_max + spacing / 2 of one of its samples
    # (samples are r_max apart, or fewer on very long edges)
    lengths = np.linalg.norm(positions[soup.succ] - positions, axis=1)
    spacing = max(r_max, float(lengths.max()) / MAX_EDGE_SAMPLES if len(lengths) else r_max)
    hits = cKDTree(positions[queried]).sparse_distance_matrix(cKDTree(samples), r_max + spacing / 2,
                                                             output_type="ndarray")
    pairs = unique_rows(np.column_stack([queried[hits["i"]], sample_edge[hits["j"]]]).astype(np.int64))
    v, e = pairs[:, 0], pairs[:, 1]
    keep = soup.polygon[v] != soup.polygon[e]
    if active is not None:
        keep &= active[v] | active[e] | active[soup.succ[e]]
    v, e = v[keep], e[keep]
    a, b = positions[e], positions[soup.succ[e]]
    ab = b - a
    t = np.einsum("ij,ij->i", positions[v] - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    foot = a + t[:, None] * ab
    distance = np.linalg.norm(positions[v] - foot, axis=1)
    r_edge = np.minimum(radii.r[e], radii.r[soup.succ[e]])
    ok = (t > 0) & (t < 1) & (distance <= np.minimum(radii.r[v], r_edge))
    v, e, a, b, r_edge = v[ok], e[ok], a[ok], b[ok], r_edge[ok]
    line_points, line_directions, parallel = intersection_lines(soup, soup.polygon[v], soup.polygon[e])
    feasible = np.empty(len(v), dtype=bool)
    c = ~parallel
    edge_reach = np.maximum(line_distance(a[c], line_points[c], line_directions[c]),
                            line_distance(b[c], line_points[c], line_directions[c]))
    feasible[c] = ((line_distance(positions[v[c]], line_points[c], line_directions[c]) <= radii.r[v[c]])
                   & (edge_reach <= r_edge[c]))
    p = parallel
    feasible[p] = (same_side(soup, soup.polygon[v[p]], soup.polygon[e[p]])
                   & (_plane_distance(soup, soup.polygon[e[p]], positions[v[p]]) <= radii.r[v[p]])
                   & (np.maximum(_plane_distance(soup, soup.polygon[v[p]], a[p]),
                                 _plane_distance(soup, soup.polygon[v[p]], b[p])) <= r_edge[p]))
    return np.column_stack([v[feasible], e[feasible]]).astype(np.int64)


def _vertex_face(soup, positions, radii, r_max, vv, ve, active, involved=None) -> np.ndarray:
    """Vertices whose projection falls inside another polygon within r(p) of its plane, as
    (vertex, face) rows ordered by face, then vertex."""
    empty = np.zeros((0, 2), np.int64)
    if soup.polygon_count == 0:
        return empty
    lo, hi = polygon_boxes(soup, positions)
    candidates = np.flatnonzero(radii.r > 0) if active is None else np.flatnonzero((radii.r > 0) & active)
    faces = np.arange(soup.polygon_count) if involved is None else np.asarray(involved, dtype=np.int64)
    if not len(candidates) or not len(faces):
        return empty
    # the candidates within r(p) of each face's box, face block by face block to bound the memory
    point, reach = positions[candidates][:, None, :], radii.r[candidates, None, None]
    vertex, face = [], []
    block = max(1, BLOCK_PAIRS // len(candidates))
    for first in range(0, len(faces), block):
        chunk = faces[first:first + block]
        near = np.all((point >= lo[chunk] - reach) & (point <= hi[chunk] + reach), axis=2)
        which_face, which_vertex = np.nonzero(near.T)
        vertex.append(candidates[which_vertex])
        face.append(chunk[which_face])
    vertex, face = np.concatenate(vertex), np.concatenate(face)
    keep = soup.polygon[vertex] != face
    vertex, face = vertex[keep], face[keep]
    keep = same_side(soup, soup.polygon[vertex], face)
    vertex, face = vertex[keep], face[keep]
    keep = _plane_distance(soup, face, positions[vertex]) <= radii.r[vertex]
    vertex, face = vertex[keep], face[keep]
    if not len(vertex):
        return empty
    local = positions[vertex] - soup.origins[face]
    x = np.einsum("ij,ij->i", local, soup.axes1[face])
    y = np.einsum("ij,ij->i", local, soup.axes2[face])
    tested, slot = np.unique(face, return_inverse=True)
    inside = shapely.contains_xy(soup.shapes(tested)[slot], x, y)
    vertex, face = vertex[inside], face[inside]
    # a vertex already matched to a vertex or an edge of the face's polygon needs no face match
    matched = np.concatenate([vv[:, 0] * soup.polygon_count + soup.polygon[vv[:, 1]],
                              vv[:, 1] * soup.polygon_count + soup.polygon[vv[:, 0]],
                              ve[:, 0] * soup.polygon_count + soup.polygon[ve[:, 1]]])
    keep = ~np.isin(vertex * soup.polygon_count + face, matched)
    return np.column_stack([vertex[keep], face[keep]]).astype(np.int64).reshape(-1, 2)


def edge_edge_matches(soup: Soup, vv: np.ndarray, ve: np.ndarray) -> np.ndarray:
    """Edges whose end points are tied by two vertex-vertex or vertex-edge matches (thesis 5.5.1).

    Every vertex-vertex match (a, b) ties each edge at a to each edge at b; a vertex-edge match
    (v, e) ties each edge at v to e. A pair of edges with two different ties matches.
    """
    firsts, seconds, reasons = [], [], []
    if len(vv):
        a, b = vv[:, 0], vv[:, 1]
        for e in (a, soup.pred[a]):
            for f in (b, soup.pred[b]):
                firsts.append(e)
                seconds.append(f)
                reasons.append(np.arange(len(vv)))
    if len(ve):
        v, e = ve[:, 0], ve[:, 1]
        for own in (v, soup.pred[v]):
            firsts.append(own)
            seconds.append(e)
            reasons.append(len(vv) + np.arange(len(ve)))
    if not firsts:
        return np.zeros((0, 2), np.int64)
    first, second, reason = np.concatenate(firsts), np.concatenate(seconds), np.concatenate(reasons)
    low, high = np.minimum(first, second), np.maximum(first, second)
    ties = unique_rows(np.column_stack([low, high, reason]))
    pairs, count = unique_rows(ties[:, :2], return_counts=True)
    return pairs[count >= 2].astype(np.int64)


def unique_rows(rows: np.ndarray, return_counts: bool = False):
    """``np.unique(rows, axis=0)`` (and the counts) for (K, m) integer rows, by one lexsort:
    numpy's row-wise unique sorts a structured view, which costs more than the whole search
    around an edit."""
    if not len(rows):
        return (rows, np.zeros(0, np.int64)) if return_counts else rows
    ordered = rows[np.lexsort(rows.T[::-1])]
    first = np.concatenate([[True], np.any(ordered[1:] != ordered[:-1], axis=1)])
    if return_counts:
        return ordered[first], np.diff(np.append(np.flatnonzero(first), len(rows)))
    return ordered[first]
