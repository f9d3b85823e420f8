"""From a snapped soup to a welded, closed mesh.

Matched vertices become one vertex; a vertex matched to another polygon's edge is inserted into
that edge, so the mesh is conforming (no T-junctions) and watertight by its indices, not only by
its geometry. The unscanned bottom is closed by a ground face on the lowest boundary loop.
Polygons with holes are written as convex pieces over their own vertices. Across an occlusion
the neighbours decide: a corner folded out past a neighbour's plane is cut back to the crease,
a notch along a crease between two polygons is filled out to the crease, a loop round several
lost sides of a solid is capped flat piece by flat piece, what stays open is capped, caps
and walls in a bordering polygon's plane become part of it, a small piece still open that
shares no vertex with the rest has its cracks welded and is capped again, and is dropped if that
does not close it.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.stats import norm

import shapely

from snapwright.geometry import (connected_labels, convex_pieces, drop_cyclic_repeats, edge_use_counts, newell_normal,
                                 plane_frame, signed_area, weld)
from snapwright.io.mesh import PolygonMesh
from snapwright.snap.extrude import close_down, edge_faces
from snapwright.snap.plane_error import height_standard_error
from snapwright.snap.search import Matches
from snapwright.snap.soup import Soup


@dataclass
class ClosedModel:
    mesh: PolygonMesh
    ground_added: bool
    ground_z: float | None
    walls_added: int = 0      # walls extruded down from open roof edges
    caps_added: int = 0       # flat open loops closed by a face of their own
    seated: int = 0           # solids standing on a face (a chimney): the face opened under them
    corners_filled: int = 0   # corners phase 1 cut off a polygon, given back from an open loop
    spikes_cut: int = 0       # polygon corners folded out past a neighbour's plane, cut back to it
    joined: int = 0           # added walls and caps in a bordering polygon's plane, made part of it
    creases_closed: int = 0   # open loops between two polygons closed by extending both to their crease
    folds_capped: int = 0     # open loops that fold into flat pieces (a chimney's lost sides), one cap each
    fragments_dropped: int = 0   # faces of small pieces left open and touching nothing by index


def weld_soup(soup: Soup, matches: Matches) -> tuple[np.ndarray, list[list[list[int]]]]:
    """(W, 3) welded vertices and, per polygon, its rings as welded vertex ids (T-junctions split)."""
    positions = soup.positions()
    cluster = connected_labels(soup.vertex_count, matches.vv)
    count = int(cluster.max()) + 1 if len(cluster) else 0
    welded = np.zeros((count, 3))
    np.add.at(welded, cluster, positions)
    welded /= np.maximum(np.bincount(cluster, minlength=count), 1)[:, None]

    inserted: dict[int, list[tuple[float, int]]] = {}
    for v, e in matches.ve.tolist():
        a, b = positions[e], positions[soup.succ[e]]
        t = float(np.dot(positions[v] - a, b - a) / max(np.dot(b - a, b - a), 1e-300))
        inserted.setdefault(e, []).append((t, int(cluster[v])))

    rings_per_polygon = []
    for polygon in range(soup.polygon_count):
        rings = []
        for ring in soup.rings_of(polygon):
            ids: list[int] = []
            for v in ring.tolist():
                ids.append(int(cluster[v]))
                ids.extend(c for _, c in sorted(inserted.get(v, [])))
            rings.append(drop_cyclic_repeats(ids))
        rings_per_polygon.append(rings)
    return welded, rings_per_polygon


def close_mesh(soup: Soup, matches: Matches, open_ground: bool = False, ground_z: float | None = None,
               ground_band: float = 0.0, points: np.ndarray | None = None,
               point_segments: np.ndarray | None = None, noise: float = 0.0) -> ClosedModel:
    """The snapped soup as one welded mesh, closed at the bottom unless ``open_ground``.

    The ground height is ``ground_z`` if given; else, where a boundary loop runs level within
    ``ground_band`` at the bottom (the walls' lower ends), where the points of the polygons
    around it end (:func:`ground_height`); else (an airborne scan: no walls reach down) the
    lowest points. Open loops that outline the building from above are closed down to it
    (:func:`snapwright.snap.extrude.close_down`).
    """
    vertices, rings_per_polygon = weld_soup(soup, matches)
    faces, groups, objects = [], [], []
    for polygon, rings in enumerate(rings_per_polygon):
        rings = [r for r in rings if len(r) >= 3]
        if not rings:
            continue
        group = soup.labels[polygon] or f"segment_{soup.segments[polygon]}"
        for face in _faces_of(soup, polygon, vertices, rings):
            faces.append(face)
            groups.append(group)
            objects.append(f"polygon_{polygon}")
    mesh = PolygonMesh(vertices, faces, groups, objects)
    if open_ground or not faces:
        return ClosedModel(mesh, False, None)
    loops = [loop for loop in boundary_loops(mesh) if _outlines_building(mesh, loop)]
    if not loops:
        return ClosedModel(mesh, False, None)
    height = ground_z
    if height is None:
        level = lowest_boundary_loop(mesh, ground_band)
        if level is not None and points is not None and point_segments is not None:
            around = {int(soup.segments[int(o.split("_")[1])]) for f, o in zip(faces, objects)
                      if len(set(f.tolist()) & set(level.tolist())) >= 2}
            z = points[np.isin(point_segments, list(around - {-1})), 2]
            height = ground_height(z, float(np.mean(vertices[level, 2])), noise)
        elif level is not None:
            height = float(np.mean(vertices[level, 2]))
        elif points is not None and point_segments is not None and np.any(point_segments >= 0):
            # claimed points only: outliers below the building must not drag the walls down;
            # where walls were scanned (but their bottom outline is broken by gaps), their lower
            # end refines the guess
            claimed = points[point_segments >= 0, 2]
            height = float(np.quantile(claimed, AIRBORNE_GROUND_QUANTILE))
            walls = [int(soup.segments[p]) for p in range(soup.polygon_count)
                     if abs(soup.normals()[p, 2]) < 0.2 and soup.segments[p] >= 0]
            if walls:
                height = ground_height(points[np.isin(point_segments, walls), 2], height, noise)
        elif points is not None and len(points):
            height = float(np.quantile(points[:, 2], AIRBORNE_GROUND_QUANTILE))
        else:
            height = float(vertices[:, 2].min())
    closed, walls, grounds = close_down(mesh, loops, float(height), ground_band)
    closed, spikes = cut_folded_spikes(closed, ground_band / 10)
    closed, creases = close_to_creases(closed, ground_band / 10)
    closed, folds = cap_folded_loops(closed, ground_band / 10)
    closed, caps, seated, corners = cap_planar_loops(closed, ground_band / 10)
    closed, joined = join_coplanar_closures(closed, JOIN_TOLERANCE * ground_band,
                                            plane_slack(soup, points, point_segments, noise))
    closed, rewelded = weld_open_fragments(closed, ground_band / 10)
    if rewelded:
        closed, more_caps, more_seated, more_corners = cap_planar_loops(closed, ground_band / 10)
        caps, seated, corners = caps + more_caps, seated + more_seated, corners + more_corners
    closed, fragments = drop_open_fragments(closed)
    return ClosedModel(closed, grounds > 0, float(height), walls, caps, seated, corners, spikes, joined, creases,
                       folds, fragments)


def weld_open_fragments(mesh: PolygonMesh, tolerance: float) -> tuple[PolygonMesh, int]:
    """``mesh`` with the open ends of each open fragment (:func:`open_fragments`) welded where they
    lie within ``tolerance`` of each other, and how many vertices that merged.

    Snapping leaves a small solid's corners a few centimetres apart where its polygons came from
    phase 1 with near-duplicate corners (the adaptive radius of such a vertex is that tiny gap, so
    its matches across are pruned): the fragment is then closed but for cracks narrower than the
    flatness the caps allow, and welding them lets its bottom loop seat on its roof.
    """
    part, fragments = open_fragments(mesh)
    if not fragments:
        return mesh, 0
    ends = np.array(sorted({v for edge, uses in edge_use_counts(mesh).items() if uses == 1 for v in edge}),
                    dtype=np.int64)
    in_fragment = np.zeros(len(mesh.vertices), dtype=bool)
    for face, label in zip(mesh.faces, part):
        if label in fragments:
            in_fragment[face] = True
    welded = weld(mesh, tolerance, among=ends[in_fragment[ends]])
    return welded, len(mesh.vertices) - len(welded.vertices)


def open_fragments(mesh: PolygonMesh) -> tuple[np.ndarray, set[int]]:
    """Per face, the label of its set of faces connected by shared vertices, and the labels of the
    open fragments: sets with an edge not used twice and under STRAY_SHARE of the largest set's
    area."""
    pairs = np.array([(int(f[0]), int(v)) for f in mesh.faces for v in f[1:]], dtype=np.int64).reshape(-1, 2)
    part = connected_labels(len(mesh.vertices), pairs)[[int(f[0]) for f in mesh.faces]]
    area = np.array([_area(mesh.vertices[f]) for f in mesh.faces])
    totals = np.bincount(part, weights=area)
    vertex_part = np.full(len(mesh.vertices), -1)
    for face, label in zip(mesh.faces, part):
        vertex_part[face] = label
    # by undirected use: a fragment's faces may disagree in orientation, which no loop follows
    open_parts = {int(vertex_part[edge[0]]) for edge, uses in edge_use_counts(mesh).items() if uses != 2}
    return part, {p for p in open_parts if totals[p] < STRAY_SHARE * totals.max()}


def drop_open_fragments(mesh: PolygonMesh) -> tuple[PolygonMesh, int]:
    """``mesh`` without its open fragments, and how many faces that dropped.

    A fragment is a set of faces that shares no vertex with the rest and has less than
    STRAY_SHARE of the area of the largest such set. One still open after all the closing is what
    an occlusion left of a small solid (one side of a chimney and a plane RANSAC fitted across two
    others, under noise about a sixth of the chimney's width): it touches its roof only where
    snapping put its corners on the roof's plane, so no loop through both can close it, and it is
    left out as :func:`snapwright.snap.stray_polygons` leaves out such pieces before welding.
    """
    if not mesh.faces:
        return mesh, 0
    part, drop = open_fragments(mesh)
    if not drop:
        return mesh, 0
    keep = [k for k, label in enumerate(part) if label not in drop]
    return (PolygonMesh(mesh.vertices, [mesh.faces[k] for k in keep], [mesh.groups[k] for k in keep],
                        [mesh.objects[k] for k in keep]), len(mesh.faces) - len(keep))


def _outline_of_one_face(mesh: PolygonMesh, loop: np.ndarray) -> bool:
    """Is ``loop`` the whole outline of a single face (an isolated polygon, which a cap would
    only double, not close)?"""
    edges = {(int(a), int(b)) for a, b in zip(loop, np.roll(loop, -1))}
    for face in mesh.faces:
        own = {(int(a), int(b)) for a, b in zip(face, np.roll(face, -1))}
        if edges <= own:
            return True
    return False


def cap_planar_loops(mesh: PolygonMesh, flatness: float) -> tuple[PolygonMesh, int, int, int]:
    """Close every open loop that is flat within ``flatness`` with a face of its own, or, where it
    lies inside a polygon in its plane, by a hole in that polygon; the mesh, caps, holes cut and
    corners filled.

    What is left open after snapping and closing the bottom is often a face phase 1 never found
    (the top of a chimney, a small cheek) whose neighbours all met around it: their edges then
    outline it exactly, and a flat outline is that face. A loop that is flat but for one vertex
    whose corner triangle lies in the plane of the polygon on its edge is that face and a corner
    phase 1 cut off that polygon (a feature about d_max wide): the polygon gets the corner back, as
    a polygon gets an open triangle on its edge that its plane holds.
    """
    faces, groups, objects = list(mesh.faces), list(mesh.groups), list(mesh.objects)
    caps = seated = corners = 0
    for loop in boundary_loops(mesh):
        if len(loop) < 3 or len(set(loop.tolist())) < len(loop):
            continue
        corner = None
        if _flatness(mesh.vertices[loop]) > flatness:
            cut = _cut_corner(mesh.vertices, faces, objects, loop, flatness)
            if cut is None:
                continue
            k, owner = cut
            # the triangle uses the loop's edges the other way round, and the rest's new edge
            corner = (loop[[k + 1 - len(loop), k, k - 1]], owner)
            loop = np.delete(loop, k)
        ring = mesh.vertices[loop]
        if not _simple(ring):
            continue
        normal = np.linalg.svd(ring - ring.mean(axis=0))[2][-1]
        if _outline_of_one_face(mesh, loop):
            continue
        opened = _open_face_under(mesh.vertices, faces, objects, loop, normal, flatness)
        if corner is not None:
            triangle, owner = corner
            faces.append(triangle)
            groups.append(groups[owner])
            objects.append(objects[owner])
            corners += 1
        if opened is not None:
            # a solid standing on a face (a chimney on its roof): the face gets the loop as a hole
            # instead of a cap that would double it inside the building
            name, pieces = opened
            keep = [k for k, o in enumerate(objects) if o != name]
            faces = [faces[k] for k in keep] + pieces
            groups = [groups[k] for k in keep] + [groups[objects.index(name)]] * len(pieces)
            objects = [objects[k] for k in keep] + [name] * len(pieces)
            seated += 1
            continue
        # an open triangle in the plane of a polygon on its edge is a corner phase 1 cut off that
        # polygon (a chimney flank's top corner): the polygon gets it back, as for _cut_corner
        owner = None if len(loop) != 3 else next(
            (o for k in range(3) if (o := _corner_owner(mesh.vertices, faces, objects, edge_faces(faces),
                                                        loop, k, flatness)) is not None), None)
        faces.append(np.asarray(loop[::-1], dtype=np.int64))   # the neighbours use the loop one way
        if owner is not None:
            groups.append(groups[owner])
            objects.append(objects[owner])
            corners += 1
            continue
        groups.append("cap")
        objects.append(f"cap_{caps}")
        caps += 1
    return PolygonMesh(mesh.vertices, faces, groups, objects), caps, seated, corners


def cap_folded_loops(mesh: PolygonMesh, flatness: float) -> tuple[PolygonMesh, int]:
    """Cut every open loop that folds into flat pieces down to its last piece, with a cap per piece
    cut off, and how many loops were cut; the last piece is left, flat, to :func:`cap_planar_loops`.

    An occlusion can take several sides of a small solid (the two sides of a chimney): the sides
    phase 1 found meet the roof and each other, and the open loop runs round the lost sides and
    the chimney's foot, flat piece by flat piece. A piece is a run of at least FOLD_PIECE loop
    vertices, flat within ``flatness``, a simple polygon and in no plane of the faces along it
    (that would double one); the longest is cut off by a chord, and so on while what is left is
    not flat. Loops longer than FOLDED_LOOP_VERTICES are left alone: the search is cubic in their
    length.
    """
    faces, groups, objects = list(mesh.faces), list(mesh.groups), list(mesh.objects)
    cut_loops = 0
    for loop in boundary_loops(mesh):
        rest = [int(v) for v in loop]
        if not SMALLEST_FOLDED_LOOP <= len(rest) <= FOLDED_LOOP_VERTICES or len(set(rest)) < len(rest) \
                or _flatness(mesh.vertices[rest]) <= flatness:
            continue
        edge_face = edge_faces(faces)
        pieces = []
        while len(rest) >= SMALLEST_FOLDED_LOOP and _flatness(mesh.vertices[rest]) > flatness:
            cut = _flat_piece(mesh.vertices, faces, edge_face, rest, flatness)
            if cut is None:
                break
            start, end = cut
            pieces.append([rest[(start + k) % len(rest)] for k in range((end - start) % len(rest) + 1)])
            rest = [rest[(end + k) % len(rest)] for k in range((start - end) % len(rest) + 1)]
        if not pieces or _flatness(mesh.vertices[rest]) > flatness or not _simple(mesh.vertices[rest]):
            continue
        for k, piece in enumerate(pieces):
            faces.append(np.asarray(piece[::-1], dtype=np.int64))   # the neighbours use the loop one way
            groups.append("cap")
            objects.append(f"fold_{cut_loops}_{k}")
        cut_loops += 1
    return PolygonMesh(mesh.vertices, faces, groups, objects), cut_loops


def _flat_piece(vertices: np.ndarray, faces: list[np.ndarray], edge_face: dict[tuple[int, int], int],
                loop: list[int], flatness: float) -> tuple[int, int] | None:
    """(start, end) of the longest run of the open ``loop`` that is a flat piece (see
    :func:`cap_folded_loops`) and leaves at least FOLD_PIECE vertices; None if none is."""
    n = len(loop)
    for size in range(n - FOLD_PIECE + 2, FOLD_PIECE - 1, -1):   # the rest keeps the run's two ends
        for start in range(n):
            run = [loop[(start + k) % n] for k in range(size)]
            if _is_flat_piece(vertices, faces, edge_face, run, flatness):
                return start, (start + size - 1) % n
    return None


def _is_flat_piece(vertices: np.ndarray, faces: list[np.ndarray], edge_face: dict[tuple[int, int], int],
                   run: list[int], flatness: float) -> bool:
    """Is the run of open-loop vertices (the last back to the first by a chord) flat, simple, and
    in the plane of no face along its loop edges?"""
    ring = vertices[run]
    if _flatness(ring) > flatness or not _simple(ring):
        return False
    for a, b in zip(run[:-1], run[1:]):
        owner = edge_face.get((a, b))
        if owner is not None:
            face = vertices[faces[owner]]
            if np.abs((ring - face.mean(axis=0)) @ newell_normal(face)).max() <= flatness:
                return False
    return True


def _simple(ring: np.ndarray) -> bool:
    """Is the (nearly flat) 3D ring a simple polygon of some area in its least-squares plane?"""
    centred = ring - ring.mean(axis=0)
    flat = shapely.Polygon(centred @ np.column_stack(plane_frame(np.linalg.svd(centred)[2][-1])))
    return flat.is_valid and flat.area > 0


def cut_folded_spikes(mesh: PolygonMesh, flatness: float) -> tuple[PolygonMesh, int]:
    """``mesh`` with the folded spikes along its open loops cut off (see :func:`_cut_spikes`), and
    how many were cut. A loop may close by that alone, or become flat enough for a cap."""
    faces = list(mesh.faces)
    cut = 0
    for loop in boundary_loops(mesh):
        if len(loop) >= 3 and len(set(loop.tolist())) == len(loop):
            cut += _cut_spikes(mesh.vertices, faces, loop, flatness)
    return PolygonMesh(mesh.vertices, faces, list(mesh.groups), list(mesh.objects)), cut


def _cut_spikes(vertices: np.ndarray, faces: list[np.ndarray], loop: np.ndarray, flatness: float) -> int:
    """How many spikes of the open ``loop`` were cut (``faces`` changed in place).

    A spike is a loop vertex s between two consecutive edges a -> s -> b of one face F that no
    other face uses, where the triangle (a, s, b) is an ear of F, and a and b lie on the plane of
    another face Q along the loop while s lies outside it: F's outline crossed the crease with Q
    (straightened corners of a notch that an occlusion cut there meet beyond it). Without s, F
    ends on the crease a -> b, where Q's plane says it does (thesis 5.5: polygons meet on their
    planes' intersection lines).
    """
    cut = 0
    changed = True
    while changed and len(loop) >= 3:
        changed = False
        edge_face = edge_faces(faces)
        uses = np.bincount(np.concatenate(faces), minlength=len(vertices))
        owners = {edge_face.get((int(a), int(b))) for a, b in zip(loop, np.roll(loop, -1))} - {None}
        for k in range(len(loop)):
            a, s, b = int(loop[k - 1]), int(loop[k]), int(loop[(k + 1) % len(loop)])
            owner = edge_face.get((a, s))
            if owner is None or owner != edge_face.get((s, b)) or uses[s] != 1:
                continue
            if not any(_beyond_plane(vertices, faces[q], a, s, b, flatness) for q in owners - {owner}):
                continue
            face = faces[owner]
            rest = face[face != s]
            if _is_ear(vertices, face, rest, [a, s, b]):
                faces[owner] = rest
                loop = np.delete(loop, k)
                cut += 1
                changed = True
                break
    return cut


def _beyond_plane(vertices: np.ndarray, face: np.ndarray, a: int, s: int, b: int, flatness: float) -> bool:
    """Do a and b lie on the plane of ``face`` (within ``flatness``) and s outside it, beyond that?"""
    ring = vertices[face]
    normal = newell_normal(ring)       # outward by the face's winding
    height = (vertices[[a, s, b]] - ring.mean(axis=0)) @ normal
    return abs(height[0]) <= flatness and abs(height[2]) <= flatness and height[1] > flatness


def _is_ear(vertices: np.ndarray, face: np.ndarray, rest: np.ndarray, triangle: list[int]) -> bool:
    """Is the face without one corner still a valid face, smaller by exactly that corner's triangle?"""
    if len(rest) < 3:
        return False
    frame = np.column_stack(plane_frame(newell_normal(vertices[face])))
    whole, without = shapely.Polygon(vertices[face] @ frame), shapely.Polygon(vertices[rest] @ frame)
    corner = shapely.Polygon(vertices[triangle] @ frame).area
    return (whole.is_valid and without.is_valid and corner > 0
            and abs(whole.area - without.area - corner) <= 1e-6 * whole.area)


def close_to_creases(mesh: PolygonMesh, flatness: float) -> tuple[PolygonMesh, int]:
    """``mesh`` with every open loop that runs in two polygons' planes only closed by extending
    both polygons to their crease, and how many loops were closed that way.

    An occlusion at a crease (a tree at the eaves) takes a notch out of both faces there; where
    snapping met the two polygons on their planes' intersection line at both ends of the notch
    (thesis 5.5), the loop is the two notches: each polygon's part of it, closed by the straight
    crease between the ends, is the face the occlusion hid. A loop edge of a third polygon counts
    to the one of the two whose plane holds it (the corner edge a notch reaches at a wall's end).
    Either new face must lie in its polygon's plane (within ``flatness``), face its way, and not
    overlap it.
    """
    faces, groups, objects = list(mesh.faces), list(mesh.groups), list(mesh.objects)
    closed = 0
    for loop in boundary_loops(mesh):
        if len(loop) < 4 or len(set(loop.tolist())) < len(loop):
            continue
        edge_face = edge_faces(faces)
        owner = [edge_face.get((int(a), int(b))) for a, b in zip(loop, np.roll(loop, -1))]
        if None in owner:
            continue
        first = {objects[f]: f for f in reversed(owner)}     # a face of each polygon on the loop
        for pair in itertools.combinations(first.values(), 2):
            side = _crease_sides(mesh.vertices, faces, objects, loop, owner, pair, flatness)
            if side is None:
                continue
            # the loop turned to start where the first polygon's part begins: two runs, one each
            start = int(np.flatnonzero(side != np.roll(side, 1))[0])
            loop, side = np.roll(loop, -start), np.roll(side, -start)
            split = int(np.flatnonzero(side != side[0])[0])
            # edges 0..split-1 are one part, with vertices 0..split; the rest the other's
            parts = [(loop[:split + 1], pair[side[0]]), (np.append(loop[split:], loop[0]), pair[1 - side[0]])]
            made = [_crease_fill(mesh.vertices, faces, objects, chain, face, flatness) for chain, face in parts]
            if any(m is None for m in made):
                continue
            for fill, (_, face) in zip(made, parts):
                faces.append(fill)
                groups.append(groups[face])
                objects.append(objects[face])
            closed += 1
            break
    return PolygonMesh(mesh.vertices, faces, groups, objects), closed


def _crease_sides(vertices: np.ndarray, faces: list[np.ndarray], objects: list[str], loop: np.ndarray,
                  owner: list[int], pair: tuple[int, int], flatness: float) -> np.ndarray | None:
    """Per edge of the open ``loop`` (used by the faces ``owner``), 0 or 1: the face of ``pair`` whose
    polygon owns it or, for another polygon's edge, whose plane holds it; None unless that splits
    the loop into two runs, one for each."""
    planes = []
    for face in pair:
        ring = vertices[faces[face]]
        planes.append((newell_normal(ring), ring.mean(axis=0)))
    names = [objects[face] for face in pair]
    side = np.full(len(loop), -1)
    for k, face in enumerate(owner):
        if objects[face] in names:
            side[k] = names.index(objects[face])
            continue
        ends = vertices[[loop[k], loop[(k + 1) % len(loop)]]]
        holds = [np.abs((ends - centre) @ normal).max() <= flatness for normal, centre in planes]
        if sum(holds) == 1:
            side[k] = holds.index(True)
    if (side < 0).any() or np.count_nonzero(side != np.roll(side, 1)) != 2:
        return None
    return side


def _crease_fill(vertices: np.ndarray, faces: list[np.ndarray], objects: list[str], chain: np.ndarray,
                 owner: int, flatness: float) -> np.ndarray | None:
    """The face that fills a polygon's part ``chain`` of an open loop (its vertices in loop order,
    the loop's edges between them used by the polygon of face ``owner``), closed by the straight
    edge from the chain's end back to its start; None where it is not that polygon's missing piece."""
    ring = vertices[faces[owner]]
    normal = newell_normal(ring)       # outward by the face's winding
    fill = np.asarray(chain[::-1], dtype=np.int64)   # the polygon uses the loop's edges the other way
    if len(fill) < 3 or np.abs((vertices[fill] - ring.mean(axis=0)) @ normal).max() > flatness:
        return None
    frame = np.column_stack(plane_frame(normal))     # counter-clockwise seen from the polygon's side
    piece = shapely.Polygon(vertices[fill] @ frame)
    if not piece.is_valid or signed_area(vertices[fill] @ frame) <= 0:
        return None
    return fill if _adds_to(vertices, faces, objects, owner, piece, frame) else None


def _adds_to(vertices: np.ndarray, faces: list[np.ndarray], objects: list[str], owner: int,
             piece: shapely.Polygon, frame: np.ndarray) -> bool:
    """Does ``piece`` (in the plane coordinates ``frame`` gives) add to the polygon of face
    ``owner``, overlapping its faces by less than 1% of its area? (The faces are made valid first: a
    face bent out of the plane can fold in projection, and GEOS then fails on the union with a side
    location conflict.)"""
    own = shapely.union_all(shapely.make_valid([shapely.Polygon(vertices[f] @ frame)
                                                for f, o in zip(faces, objects) if o == objects[owner]]))
    return piece.intersection(own).area < 0.01 * piece.area


def join_coplanar_closures(mesh: PolygonMesh, tolerance: float,
                           slack: Callable[[str, np.ndarray], np.ndarray] | None = None) -> tuple[PolygonMesh, int]:
    """Walls and caps the closing added that lie in the plane of a polygon they border (within
    ``tolerance``, facing its way) made part of that polygon; the mesh and how many were joined.

    They fill what an occlusion took from that polygon (a notch at a crease): one surface of the
    building, so one polygon, as the coplanar faces of the truth are. Nothing moves: a face off
    the plane by more (a wall hung straight down below a wall that leans by a milliradian) stays
    a face of its own, since moving the vertices it shares would bend the faces around them.
    A cap is joined too where ``slack(polygon, vertices)`` (per vertex, how far off the polygon's
    plane its points leave a place uncertain: :func:`plane_slack`) holds its vertices: an
    occlusion that cut a corner off a chimney's flank leaves a cap whose far corner the
    neighbours' planes put a fraction of a millimetre off the flank's plane, well inside what the
    flank's few hundred points fix.
    """
    objects, groups = list(mesh.objects), list(mesh.groups)
    edge_face = edge_faces(mesh.faces)
    joined = 0
    changed = True
    while changed:
        changed = False
        for index, face in enumerate(mesh.faces):
            if objects[index].startswith("polygon_") or groups[index] == "ground":
                continue
            normal = newell_normal(mesh.vertices[face])
            for a, b in zip(face.tolist(), np.roll(face, -1).tolist()):
                other = edge_face.get((b, a))
                if other is None or not objects[other].startswith("polygon_"):
                    continue
                ring = mesh.vertices[mesh.faces[other]]
                own = newell_normal(ring)
                off = np.abs((mesh.vertices[face] - ring.mean(axis=0)) @ own)
                allowed = tolerance
                if slack is not None and groups[index] == "cap":
                    allowed = np.maximum(tolerance, slack(objects[other], mesh.vertices[face]))
                if own @ normal > 0 and np.all(off <= allowed):
                    objects[index], groups[index] = objects[other], groups[other]
                    joined += 1
                    changed = True
                    break
    return PolygonMesh(mesh.vertices, list(mesh.faces), groups, objects), joined


def plane_slack(soup: Soup, points: np.ndarray | None, point_segments: np.ndarray | None,
                noise: float) -> Callable[[str, np.ndarray], np.ndarray] | None:
    """For :func:`join_coplanar_closures`: given a snapped polygon's object name and places (K, 3),
    PLANE_SIGMAS standard errors of its plane there by its segment's points
    (:func:`snapwright.snap.plane_error.height_standard_error`); None without points or noise."""
    if points is None or point_segments is None or noise <= 0:
        return None
    normals = soup.normals()

    def slack(name: str, at: np.ndarray) -> np.ndarray:
        polygon = int(name.split("_")[1])
        segment = int(soup.segments[polygon])
        if segment < 0:        # drawn in the editor: no points of its own
            return np.zeros(len(at))
        own = points[point_segments == segment]
        return PLANE_SIGMAS * height_standard_error(own, normals[polygon], noise, at)
    return slack


def _area(ring: np.ndarray) -> float:
    """The area of a (nearly flat) 3D ring: half the length of its cross-product sum."""
    centred = ring - ring.mean(axis=0)
    return float(np.linalg.norm(np.cross(centred, np.roll(centred, -1, axis=0)).sum(axis=0)) / 2)


def _flatness(ring: np.ndarray) -> float:
    """The largest distance of the points from their least-squares plane."""
    centred = ring - ring.mean(axis=0)
    return float(np.abs(centred @ np.linalg.svd(centred)[2][-1]).max())


def _cut_corner(vertices: np.ndarray, faces: list[np.ndarray], objects: list[str], loop: np.ndarray,
                flatness: float) -> tuple[int, int] | None:
    """(k, face) where the open ``loop`` without its vertex k is flat within ``flatness`` and the
    triangle at k lies in the plane of ``face``, which borders the loop at k, outside it: the
    corner phase 1 cut off that face's polygon. None when no vertex does."""
    if len(loop) < 4:
        return None
    edge_face = edge_faces(faces)
    rest = [_flatness(vertices[np.delete(loop, k)]) for k in range(len(loop))]
    for k in np.argsort(rest):
        if rest[k] > flatness:
            break
        owner = _corner_owner(vertices, faces, objects, edge_face, loop, int(k), flatness)
        if owner is not None:
            return int(k), owner
    return None


def _corner_owner(vertices: np.ndarray, faces: list[np.ndarray], objects: list[str],
                  edge_face: dict[tuple[int, int], int], loop: np.ndarray, k: int, flatness: float) -> int | None:
    """The face bordering the open ``loop`` at its vertex k whose plane holds the triangle of the
    loop's corner at k within ``flatness`` and whose polygon that triangle adds to (outside it)."""
    before, at, after = int(loop[k - 1]), int(loop[k]), int(loop[(k + 1) % len(loop)])
    triangle = vertices[[before, at, after]]
    for owner in sorted({edge_face.get((before, at)), edge_face.get((at, after))} - {None}):
        ring = vertices[faces[owner]]
        normal = newell_normal(ring)
        if np.abs((triangle - ring.mean(axis=0)) @ normal).max() > flatness:
            continue
        frame = np.column_stack(plane_frame(normal))
        corner = shapely.Polygon(triangle @ frame)
        if corner.area > 0 and _adds_to(vertices, faces, objects, owner, corner, frame):
            return owner
    return None


def _open_face_under(vertices: np.ndarray, faces: list[np.ndarray], objects: list[str], loop: np.ndarray,
                     normal: np.ndarray, flatness: float) -> tuple[str, list[np.ndarray]] | None:
    """The polygon (object) whose plane holds the flat open ``loop`` inside it, and its faces
    rebuilt with the loop as one more hole; None when no polygon lies under the loop."""
    centre = vertices[loop].mean(axis=0)
    for name in dict.fromkeys(objects):
        own = [f for f, o in zip(faces, objects) if o == name]
        ring = vertices[own[0]]
        own_normal = newell_normal(ring)       # oriented by the face's winding
        if abs(own_normal @ normal) < 1 - 1e-4 or abs((vertices[loop] - ring.mean(axis=0)) @ own_normal).max() > flatness:
            continue
        rings = boundary_loops(PolygonMesh(vertices, own, ["x"] * len(own), ["x"] * len(own)))
        frame = np.column_stack(plane_frame(own_normal))     # counter-clockwise seen from its side

        def flat(ids):
            return (vertices[ids] - centre) @ frame

        def area(ids):
            return signed_area(flat(ids))

        exterior = max(rings, key=lambda r: abs(area(r)), default=None)
        if exterior is None or area(exterior) <= 0:
            continue
        holes = [r for r in rings if r is not exterior]
        region = shapely.Polygon(flat(exterior), [flat(h) for h in holes])
        hole = np.asarray(loop[::-1], dtype=np.int64)    # the polygon uses the rim against its walls
        if not region.is_valid or area(hole) >= 0 or not region.contains_properly(shapely.Polygon(flat(hole))):
            continue
        ids = np.concatenate([exterior, *holes, hole])
        ends = np.cumsum([len(exterior), *map(len, holes), len(hole)]).tolist()
        pieces = [ids[piece] for piece in convex_pieces(flat(ids), ends)]
        return name, [p if area(p) > 0 else p[::-1] for p in pieces]
    return None


# A piece with less area than this share of the largest is stray (snap.stray_polygons) or, left open
# after closing, a fragment (drop_open_fragments).
STRAY_SHARE = 0.05
# A closing face lies in a polygon's plane where its vertices do within this share of r_max: as
# welding leaves matched vertices after the closing pass (thesis 5.5.2), far below any noise.
JOIN_TOLERANCE = 1e-5
# A cap lies in a polygon's plane where its vertices do within this many standard errors of
# that plane by its points (plane_slack).
PLANE_SIGMAS = 3.0
# A flat piece of a folded open loop has at least this many vertices (any three are flat), and
# so does what is left; loops with more vertices than FOLDED_LOOP_VERTICES are not searched (a
# chimney that lost two sides leaves eight).
FOLD_PIECE = 4
SMALLEST_FOLDED_LOOP = 2 * FOLD_PIECE - 2    # a piece and the rest share the chord's two ends
FOLDED_LOOP_VERTICES = 16
# Loops smaller than this share of the building's outline area (seen from above) are cracks
# left between polygons, not the building's open outline: they are left as they are.
OUTLINE_SHARE = 0.05
# Airborne scans: the ground is taken at this quantile of the points' heights.
AIRBORNE_GROUND_QUANTILE = 0.001


def _outlines_building(mesh: PolygonMesh, loop: np.ndarray) -> bool:
    xy = mesh.vertices[loop, :2]
    area = abs(0.5 * (np.dot(xy[:, 0], np.roll(xy[:, 1], -1)) - np.dot(np.roll(xy[:, 0], -1), xy[:, 1])))
    hull = shapely.MultiPoint(mesh.vertices[:, :2]).convex_hull.area
    return hull > 0 and area >= OUTLINE_SHARE * hull and shapely.Polygon(xy).is_valid


def _faces_of(soup: Soup, polygon: int, vertices: np.ndarray, rings: list[list[int]]) -> list[np.ndarray]:
    if len(rings) == 1:
        return [np.asarray(rings[0], dtype=np.int64)]
    ids = np.concatenate([np.asarray(r) for r in rings])
    flat = soup.to_frame(polygon, vertices[ids])
    ends = np.cumsum([len(r) for r in rings]).tolist()
    return [ids[piece] for piece in convex_pieces(flat, ends)]


def boundary_loops(mesh: PolygonMesh) -> list[np.ndarray]:
    """Closed chains of edges used by one face side only, each in the direction its face uses it."""
    used: dict[tuple[int, int], int] = {}
    for face in mesh.faces:
        for a, b in zip(face.tolist(), np.roll(face, -1).tolist()):
            used[(a, b)] = used.get((a, b), 0) + 1
    following: dict[int, list[int]] = {}
    for (a, b) in used:
        if (b, a) not in used:
            following.setdefault(a, []).append(b)
    loops = []
    while following:
        start = next(iter(following))
        loop = [start]
        node = start
        while True:
            nexts = following.get(node)
            if not nexts:
                break
            nxt = nexts.pop()
            if not nexts:
                del following[node]
            if nxt == start:
                loops.append(np.asarray(loop, dtype=np.int64))
                break
            loop.append(nxt)
            node = nxt
    return loops


def lowest_boundary_loop(mesh: PolygonMesh, band: float) -> np.ndarray | None:
    """The boundary loop lowest in height whose vertices span at most ``band`` in height and that
    encloses an area seen from above."""
    best, best_z = None, np.inf
    top = mesh.vertices[:, 2].max()
    for loop in boundary_loops(mesh):
        if len(loop) < 3:
            continue
        z = mesh.vertices[loop, 2]
        if z.max() - z.min() > band or z.mean() > top - band:
            continue   # not level, or nothing stands on it (the rim of a flat roof)
        xy = mesh.vertices[loop, :2]
        area = 0.5 * abs(np.dot(xy[:, 0], np.roll(xy[:, 1], -1)) - np.dot(np.roll(xy[:, 0], -1), xy[:, 1]))
        if area > 0 and z.mean() < best_z:
            best, best_z = loop, z.mean()
    return best


def ground_height(z: np.ndarray, start: float, noise: float) -> float:
    """Where the wall points end at the bottom: maximum likelihood under blurred uniform sampling.

    Near the ground, wall points are spread evenly in height above the ground height g and then
    displaced by Gaussian noise of scale ``noise``, so within a window around the first guess
    ``start`` their heights have density proportional to Phi((z - g) / noise). The maximum of the
    likelihood over g uses every point near the edge, not only the lowest few.
    """
    sigma = max(noise, 1e-9)
    lo, hi = start - 4 * sigma, start + 8 * sigma
    z = z[(z >= lo) & (z <= hi)]
    if len(z) < 20:
        return start

    def psi(x):
        return x * norm.cdf(x) + norm.pdf(x)

    def negative_log_likelihood(g: float) -> float:
        mass = sigma * (psi((hi - g) / sigma) - psi((lo - g) / sigma))
        return -(np.sum(norm.logcdf((z - g) / sigma)) - len(z) * np.log(mass))

    best = minimize_scalar(negative_log_likelihood, bounds=(start - 3 * sigma, start + 3 * sigma), method="bounded",
                           options={"xatol": 1e-4 * sigma})
    return float(best.x) if best.success else start
