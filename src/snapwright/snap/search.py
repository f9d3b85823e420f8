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

PARALLEL_SINE = np.sin(np.radians(2.0))
MAX_EDGE_SAMPLES = 256   # per edge: keeps an absurdly small r_max from exhausting memory   # planes closer than this in angle have no stable intersection line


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
            return np.unique(both, axis=0) if len(both) else both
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
    for index in (range(soup.polygon_count) if polygons is None else polygons):
        members = order[bounds[index]:bounds[index + 1]]
        a = soup.xy[members]                          # edge starts
        b = soup.xy[soup.succ[members]]               # edge ends
        p = soup.xy[members]
        d = _point_segment_distances(p, a, b)         # (k vertices, k edges)
        incident = (members[:, None] == members[None, :]) | (members[:, None] == soup.succ[members][None, :])
        d[incident] = np.inf
        result[members] = d.min(axis=1) if len(members) else np.inf
    return result


def _point_segment_distances(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, m) distances of n points to m segments a-b (any dimension)."""
    ab = b - a
    length2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    t = np.clip(np.einsum("nmd,md->nm", p[:, None, :] - a[None, :, :], ab) / length2, 0.0, 1.0)
    foot = a[None, :, :] + t[..., None] * ab[None, :, :]
    return np.linalg.norm(p[:, None, :] - foot, axis=-1)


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


def _line_distance(points: np.ndarray, line_points: np.ndarray, line_directions: np.ndarray) -> np.ndarray:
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
    ok[crossing] = ((_line_distance(first[crossing], line_points[crossing], line_directions[crossing]) <= reach1[crossing])
                    & (_line_distance(second[crossing], line_points[crossing], line_directions[crossing]) <= reach2[crossing]))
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


def find_matches(soup: Soup, r_max: float, active: np.ndarray | None = None) -> tuple[Matches, Radii]:
    """All vertex-vertex, vertex-edge and vertex-face matches (before pruning), and the radii.

    ``active`` (V,) bool restricts the search to matches with at least one active vertex or edge
    (the re-snap after an edit); None searches everywhere.
    """
    positions = soup.positions()
    tree = cKDTree(positions)
    involved = None
    if active is not None:
        # every partner of an active element lies within r_max of it: only polygons whose box
        # comes that close to the active vertices matter (a box, so that long edges count)
        lo = np.full((soup.polygon_count, 3), np.inf)
        hi = np.full((soup.polygon_count, 3), -np.inf)
        np.minimum.at(lo, soup.polygon, positions)
        np.maximum.at(hi, soup.polygon, positions)
        reach = positions[active]
        if len(reach):
            low, high = reach.min(axis=0) - 2 * r_max, reach.max(axis=0) + 2 * r_max
            involved = np.flatnonzero(np.all((hi >= low) & (lo <= high), axis=1))
        else:
            involved = np.zeros(0, np.int64)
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
    hits = cKDTree(samples).query_ball_point(positions[queried], r_max + spacing / 2, return_sorted=False)
    vertex = np.repeat(queried, [len(h) for h in hits])
    edge = sample_edge[np.concatenate([np.asarray(h, dtype=np.int64) for h in hits])] if len(vertex) else vertex
    pairs = np.unique(np.column_stack([vertex, edge]), axis=0)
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
    edge_reach = np.maximum(_line_distance(a[c], line_points[c], line_directions[c]),
                            _line_distance(b[c], line_points[c], line_directions[c]))
    feasible[c] = ((_line_distance(positions[v[c]], line_points[c], line_directions[c]) <= radii.r[v[c]])
                   & (edge_reach <= r_edge[c]))
    p = parallel
    feasible[p] = (same_side(soup, soup.polygon[v[p]], soup.polygon[e[p]])
                   & (_plane_distance(soup, soup.polygon[e[p]], positions[v[p]]) <= radii.r[v[p]])
                   & (np.maximum(_plane_distance(soup, soup.polygon[v[p]], a[p]),
                                 _plane_distance(soup, soup.polygon[v[p]], b[p])) <= r_edge[p]))
    return np.column_stack([v[feasible], e[feasible]]).astype(np.int64)


def _vertex_face(soup, positions, radii, r_max, vv, ve, active, involved=None) -> np.ndarray:
    """Vertices whose projection falls inside another polygon within r(p) of its plane."""
    if soup.polygon_count == 0:
        return np.zeros((0, 2), np.int64)
    lo = np.full((soup.polygon_count, 3), np.inf)
    hi = np.full((soup.polygon_count, 3), -np.inf)
    np.minimum.at(lo, soup.polygon, positions)
    np.maximum.at(hi, soup.polygon, positions)
    already = set(zip(vv[:, 0].tolist(), soup.polygon[vv[:, 1]].tolist()))
    already |= set(zip(vv[:, 1].tolist(), soup.polygon[vv[:, 0]].tolist()))
    already |= set(zip(ve[:, 0].tolist(), soup.polygon[ve[:, 1]].tolist()))
    candidates = np.flatnonzero(radii.r > 0) if active is None else np.flatnonzero((radii.r > 0) & active)
    result = []
    for face in (range(soup.polygon_count) if involved is None else involved):
        near = candidates[np.all((positions[candidates] >= lo[face] - radii.r[candidates, None])
                                 & (positions[candidates] <= hi[face] + radii.r[candidates, None]), axis=1)]
        near = near[soup.polygon[near] != face]
        near = near[same_side(soup, soup.polygon[near], np.full(len(near), face))]
        if not len(near):
            continue
        near = near[_plane_distance(soup, np.full(len(near), face), positions[near]) <= radii.r[near]]
        if not len(near):
            continue
        flat = soup.to_frame(face, positions[near])
        inside = shapely.contains_xy(soup.shape(face), flat[:, 0], flat[:, 1])
        for vertex in near[inside]:
            if (int(vertex), face) not in already:
                result.append((int(vertex), face))
    return np.array(result, dtype=np.int64).reshape(-1, 2)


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
    ties = np.unique(np.column_stack([low, high, reason]), axis=0)
    pairs, count = np.unique(ties[:, :2], axis=0, return_counts=True)
    return pairs[count >= 2].astype(np.int64)
