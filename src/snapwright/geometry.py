"""Small geometric helpers shared by synthesis and evaluation: planes, triangulation, welding."""

from __future__ import annotations

import mapbox_earcut
import numpy as np
import shapely
from shapely.geometry import Polygon, box as rectangle
from scipy.spatial import cKDTree

from snapwright.io.mesh import PolygonMesh


def newell_normal(ring: np.ndarray) -> np.ndarray:
    """Unit normal of a (k, 3) polygon by Newell's method (robust for concave rings)."""
    nxt = np.roll(ring, -1, axis=0)
    normal = np.array([np.sum((ring[:, 1] - nxt[:, 1]) * (ring[:, 2] + nxt[:, 2])),
                       np.sum((ring[:, 2] - nxt[:, 2]) * (ring[:, 0] + nxt[:, 0])),
                       np.sum((ring[:, 0] - nxt[:, 0]) * (ring[:, 1] + nxt[:, 1]))])
    length = np.linalg.norm(normal)
    return normal / length if length > 0 else normal


def plane_frame(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (u, v) with u x v = normal; u horizontal for non-horizontal planes."""
    normal = np.asarray(normal, dtype=np.float64)
    up = np.array([0.0, 0.0, 1.0])
    u = np.cross(up, normal)
    if np.linalg.norm(u) < 1e-9:          # horizontal plane: u along x
        u = np.array([1.0, 0.0, 0.0]) if normal[2] > 0 else np.array([-1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    return u, v


def triangulate_polygon(ring: np.ndarray) -> np.ndarray:
    """(t, 3) vertex indices into ``ring`` (k, 3) by ear clipping in the polygon's plane.

    Concave polygons are triangulated correctly, not fanned.  Degenerate rings
    (zero area) give no triangles.
    """
    normal = newell_normal(ring)
    if not normal.any():
        return np.zeros((0, 3), dtype=np.int64)
    u, v = plane_frame(normal)
    flat = np.column_stack([ring @ u, ring @ v])
    triangles = mapbox_earcut.triangulate_float64(flat, np.array([len(ring)], dtype=np.uint32))
    return np.asarray(triangles, dtype=np.int64).reshape(-1, 3)


def triangulate_mesh(mesh: PolygonMesh) -> tuple[np.ndarray, np.ndarray]:
    """All faces as triangles: ((T, 3) vertex indices, (T,) index of the source face)."""
    triangles, sources = [], []
    for i, face in enumerate(mesh.faces):
        local = triangulate_polygon(mesh.vertices[face])
        triangles.append(face[local])
        sources.append(np.full(len(local), i))
    if not triangles:
        return np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate(triangles).reshape(-1, 3), np.concatenate(sources)


def weld(mesh: PolygonMesh, tolerance: float, among: np.ndarray | None = None) -> PolygonMesh:
    """Merge vertices closer than ``tolerance`` (only those indexed by ``among``, where given);
    drop repeated corners that welding creates."""
    if len(mesh.vertices) == 0:
        return mesh
    candidates = np.arange(len(mesh.vertices)) if among is None else np.asarray(among, dtype=np.int64)
    pairs = candidates[cKDTree(mesh.vertices[candidates]).query_pairs(tolerance, output_type="ndarray")]
    remap = connected_labels(len(mesh.vertices), pairs)
    # the first vertex of each group stands for it
    used = np.unique(remap, return_index=True)[1]
    faces, groups, objects = [], [], []
    for face, group, obj in zip(mesh.faces, mesh.groups, mesh.objects):
        ring = remap[face]
        ring = ring[np.r_[True, ring[1:] != ring[:-1]]]
        if len(ring) > 1 and ring[0] == ring[-1]:
            ring = ring[:-1]
        if len(ring) >= 3:
            faces.append(ring)
            groups.append(group)
            objects.append(obj)
    return PolygonMesh(mesh.vertices[used], faces, groups, objects)


def connected_labels(count: int, pairs: np.ndarray) -> np.ndarray:
    """(count,) label 0..C-1 of the connected group of each of ``count`` items joined by ``pairs``
    (union-find; groups numbered in the order of their smallest member)."""
    parent = np.arange(count)

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return int(i)

    for a, b in np.asarray(pairs, dtype=np.int64).reshape(-1, 2).tolist():
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([root(i) for i in range(count)], dtype=np.int64)
    return np.unique(roots, return_inverse=True)[1].reshape(-1) if count else roots


def signed_area(xy: np.ndarray) -> float:
    """Signed area of a 2D ring (k, 2): positive when counter-clockwise."""
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def drop_cyclic_repeats(ids: list[int]) -> list[int]:
    """A ring of vertex ids without consecutive repeats (counting the last and first as neighbours)."""
    return [v for k, v in enumerate(ids) if v != ids[k - 1]] if len(ids) > 1 else list(ids)


def conform(mesh: PolygonMesh, tolerance: float) -> tuple[PolygonMesh, int]:
    """Insert every vertex lying on a face edge into that edge (removes T-junctions).

    Returns the conforming mesh and the number of vertices inserted.
    """
    tree = cKDTree(mesh.vertices)
    inserted = 0
    faces = []
    for face in mesh.faces:
        ring: list[int] = []
        for a, b in zip(face, np.roll(face, -1)):
            ring.append(int(a))
            pa, pb = mesh.vertices[a], mesh.vertices[b]
            edge = pb - pa
            length = np.linalg.norm(edge)
            if length <= tolerance:
                continue
            near = tree.query_ball_point((pa + pb) / 2, length / 2 + tolerance)
            candidates = []
            for c in near:
                if c in (a, b):
                    continue
                t = np.dot(mesh.vertices[c] - pa, edge) / length ** 2
                if tolerance / length < t < 1 - tolerance / length and \
                        np.linalg.norm(pa + t * edge - mesh.vertices[c]) <= tolerance:
                    candidates.append((t, c))
            for _, c in sorted(candidates):
                ring.append(int(c))
                inserted += 1
        faces.append(np.array(ring))
    return PolygonMesh(mesh.vertices, faces, list(mesh.groups), list(mesh.objects)), inserted


def edge_use_counts(mesh: PolygonMesh) -> dict[tuple[int, int], int]:
    """How many face sides use each undirected edge."""
    counts: dict[tuple[int, int], int] = {}
    for face in mesh.faces:
        for a, b in zip(face, np.roll(face, -1)):
            key = (int(min(a, b)), int(max(a, b)))
            counts[key] = counts.get(key, 0) + 1
    return counts


def closed_by_index(mesh: PolygonMesh) -> bool:
    """Watertight by vertex index (no welding tolerance): faces, and every edge used by exactly two."""
    return bool(mesh.faces) and all(count == 2 for count in edge_use_counts(mesh).values())


def hole_free(region: shapely.Geometry) -> list[Polygon]:
    """Split a region into polygons without holes by cutting at every hole vertex's u coordinate."""
    result = []
    for polygon in getattr(region, "geoms", [region]):
        if not polygon.interiors:
            result.append(polygon)
            continue
        cuts = np.unique(np.concatenate([np.asarray(r.coords)[:, 0] for r in polygon.interiors]))
        lo_u, lo_v, hi_u, hi_v = polygon.bounds
        edges = np.r_[lo_u - 1, cuts, hi_u + 1]
        for a, b in zip(edges[:-1], edges[1:]):
            strip = polygon.intersection(rectangle(a, lo_v - 1, b, hi_v + 1))
            result.extend(p for p in getattr(strip, "geoms", [strip]) if isinstance(p, Polygon) and p.area > 1e-9)
    return result


def convex_pieces(flat: np.ndarray, ring_ends: list[int]) -> list[np.ndarray]:
    """A polygon with holes as convex pieces that use only its own vertices (no new points).

    ``flat`` (k, 2) holds the exterior (counter-clockwise) then each hole; ``ring_ends`` the end
    index of every ring. Ear clipping, then neighbouring triangles merged while the union stays
    convex (Hertel-Mehlhorn), so neighbours sharing the polygon's edges see no T-junctions.
    """
    flat = np.asarray(flat, dtype=np.float64)
    pieces: list[list[int] | None] = [list(t) for t in conforming_triangles(flat, ring_ends)]
    owner = {edge: index for index, piece in enumerate(pieces) for edge in _ring_edges(piece)}
    # one pass over the diagonals (each shared edge once), the owners kept as pieces merge
    for a, b in list(owner):
        first, second = owner.get((a, b)), owner.get((b, a))
        if first is None or second is None or first == second:
            continue
        union = _splice(pieces[first], pieces[second], a, b)
        if _is_convex(flat[union]):
            for edge in _ring_edges(pieces[second]):
                owner[edge] = first
            del owner[(a, b)], owner[(b, a)]
            pieces[first], pieces[second] = union, None
    return [np.asarray(p, dtype=np.int64) for p in pieces if p is not None]


def _ring_edges(ring: list[int]) -> list[tuple[int, int]]:
    return list(zip(ring, ring[1:] + ring[:1]))


def conforming_triangles(flat: np.ndarray, ring_ends: list[int]) -> np.ndarray:
    """(T, 3) indices into ``flat`` (exterior, then holes) covering the polygon, every vertex a
    corner of the triangles it touches (ear clipping, split where a side runs over a vertex)."""
    flat = np.asarray(flat, dtype=np.float64)
    triangles = np.asarray(mapbox_earcut.triangulate_float64(
        flat, np.asarray(ring_ends, dtype=np.uint32)), dtype=np.int64).reshape(-1, 3)
    return np.array(_split_at_collinear_vertices([list(t) for t in triangles], flat), dtype=np.int64).reshape(-1, 3)


def _split_at_collinear_vertices(triangles: list[list[int]], flat: np.ndarray) -> list[list[int]]:
    """Triangles split until no polygon vertex lies inside one of their sides.

    Ear clipping may span a side across vertices in line with it (holes whose edges line up);
    a piece with such a side would leave a T-junction where its neighbours end. Zero-area pieces
    are dropped: a split at a vertex on a triangle's own side leaves one (a, p, p) that would use
    the side twice more, and splitting a degenerate piece again would never end.
    """
    scale = float(np.ptp(flat, axis=0).max()) if len(flat) else 0.0
    tolerance = 1e-9 * scale
    result, todo = [], list(triangles)
    while todo:
        a, b, c = todo.pop()
        (ax, ay), (bx, by), (cx, cy) = flat[a], flat[b], flat[c]
        if abs((bx - ax) * (cy - ay) - (by - ay) * (cx - ax)) <= 1e-12 * scale ** 2:
            continue
        for first, second, third in ((a, b, c), (b, c, a), (c, a, b)):
            side = flat[second] - flat[first]
            length = float(np.hypot(*side))
            if length == 0:
                continue
            relative = flat - flat[first]
            t = relative @ side / length ** 2
            off = np.abs(relative[:, 0] * side[1] - relative[:, 1] * side[0]) / length
            inside = np.flatnonzero((t > 1e-9) & (t < 1 - 1e-9) & (off <= tolerance))
            if len(inside):
                p = int(inside[0])
                todo += [[first, p, third], [p, second, third]]
                break
        else:
            result.append([a, b, c])
    return result


def _splice(first: list[int], second: list[int], a: int, b: int) -> list[int]:
    """The ring of two counter-clockwise rings sharing edge a -> b (first) / b -> a (second)."""
    i = first.index(b)
    first = first[i:] + first[:i]            # starts at b, ends at a
    j = second.index(a)
    second = second[j:] + second[:j]         # starts at a, ends at b
    return first[:-1] + second[:-1]


def _is_convex(ring: np.ndarray) -> bool:
    d1 = np.roll(ring, -1, axis=0) - ring
    d2 = np.roll(ring, -2, axis=0) - np.roll(ring, -1, axis=0)
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    scale = np.linalg.norm(d1, axis=1) * np.linalg.norm(d2, axis=1)
    return bool(np.all(cross >= -1e-12 * scale))
