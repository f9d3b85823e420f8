"""A 2.5D closure for airborne scans: the snapped roof polygons as prisms standing on the ground.

An airborne scan sees roofs and hardly any walls, so the model is a height field: seen from above,
every spot of the footprint lies under one roof plane. Where snapping (thesis 5.5) leaves gaps
between roof parts, or an upper roof's outline would have to come down onto a lower roof rather
than the ground, this closure builds the solid from the roof planes instead of from the outlines'
topology (beyond the thesis, which leaves such models to the user's edits):

1. the roof polygons seen from above are overlaid into regions under one plane each
   (:mod:`snapwright.snap.roofregions`), whose corners become shared columns;
2. each region's outline is lifted onto its plane. Columns where neighbouring planes nearly meet
   move onto the planes' intersection (a ridge gets no sliver of wall), a low roof's corner wedged
   between higher ones is cut off (its column would carry four walls), and a partition edge is
   split where the planes on its two sides cross along it;
3. vertical walls stand on every partition edge between regions of different heights and on the
   outline down to the ground; each wall holds every height other faces have at its ends, so the
   solid is closed by vertex index (no T-junctions), and the ground face has the footprint's holes.
   Roof faces lie on their planes, walls are vertical, the ground is level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from scipy.spatial import cKDTree

from snapwright.errors import SnapwrightError
from snapwright.geometry import (closed_by_index, connected_labels, convex_pieces, drop_cyclic_repeats,
                                 newell_normal, signed_area)
from snapwright.io.mesh import PolygonMesh
from snapwright.model import PlanarPolygon
from snapwright.snap.extrude import WALL_SINE, ground_faces
from snapwright.snap.roofregions import PINCH_FILL, Roof, roof_regions
from snapwright.summary import mean_spacing

WELD = 1e-4            # x tolerance: columns (and heights at one column) this close are one
RIDGE_BAND = 0.25      # x tolerance: planes this close in height at a column are moved to meet there
MOVE_SHARE = 0.3       # a column moves at most this share of its shortest edge (no edge flips)
SUPPORT_BAND = 3.0     # x noise: points this close to a plane support it
GAP_SPACINGS = 5.0     # the widest gap between roofs closed, in point spacings (as r_max's default)
AIRBORNE_WALL_SHARE = 0.2   # an airborne scan has less than this share of its claimed points on walls
BENT = 1e-4            # x tolerance: a face whose corners leave its plane by more is bent
STEEP = 0.2            # |n_z| below this: a wall segment (as close.py counts them)


@dataclass
class RoofPrisms:
    """The closed solid: roof faces are objects ``polygon_<i>``, then ``wall_<k>`` and ``ground``."""

    mesh: PolygonMesh
    ground_z: float
    walls: int


def looks_airborne(normals: np.ndarray, point_segments: np.ndarray | None, polygon_segments: np.ndarray) -> bool:
    """Is this a scan from the air: less than AIRBORNE_WALL_SHARE of the claimed points on walls?

    ``normals`` (P, 3) and ``polygon_segments`` (P,) are the polygons' planes and segments. Without
    points, the polygons decide: most of them are not walls.
    """
    steep = np.abs(np.asarray(normals)[:, 2]) < STEEP
    if point_segments is None or not np.any(point_segments >= 0):
        return bool(len(steep)) and steep.mean() < 0.5
    claimed = point_segments[point_segments >= 0]
    walls = np.asarray(polygon_segments)[steep]
    return bool(np.isin(claimed, walls[walls >= 0]).mean() < AIRBORNE_WALL_SHARE)


def stacked_roofs(mesh: PolygonMesh, share: float = 0.02) -> bool:
    """Do the up-facing faces of ``mesh`` overlap seen from above (one roof over another)?

    A closed 2.5D model covers its footprint once; extruding every open outline to the ground
    instead puts an upper roof's walls through the roof below it.
    """
    shapes, total = [], 0.0
    for face in mesh.faces:
        ring = mesh.vertices[face]
        if newell_normal(ring)[2] > WALL_SINE:
            shape = shapely.make_valid(shapely.Polygon(ring[:, :2]))
            shapes.append(shape)
            total += shape.area
    if not shapes:
        return False
    return total > (1 + share) * shapely.union_all(shapes).area


def bent_faces(mesh: PolygonMesh, tolerance: float) -> bool:
    """Has ``mesh`` a face whose corners leave its plane by more than ``tolerance``? Welding and
    extruding can close a model only by bending a face; a project keeps every polygon planar,
    and there the model opens again."""
    for face in mesh.faces:
        ring = mesh.vertices[face]
        if np.abs((ring - ring.mean(axis=0)) @ newell_normal(ring)).max() > tolerance:
            return True
    return False


def cracked_ground(mesh: PolygonMesh, tolerance: float) -> bool:
    """Has the ground of ``mesh`` a hole narrower than twice ``tolerance``? Extruding the outline
    of a crack between roof parts down to the ground makes such a courtyard; the 2.5D closure
    closes gaps that narrow."""
    ground = [shapely.Polygon(mesh.vertices[f][:, :2]) for f, g in zip(mesh.faces, mesh.groups) if g == "ground"]
    for part in shapely.get_parts(shapely.union_all([shapely.make_valid(g) for g in ground])):
        for hole in getattr(part, "interiors", []):
            if shapely.Polygon(hole).buffer(-tolerance, join_style="mitre").is_empty:
                return True
    return False


def roof_prisms(polygons: list[PlanarPolygon], ground: float, tolerance: float,
                points: np.ndarray | None = None, noise: float = 0.0,
                labels: list[str] | None = None) -> RoofPrisms:
    """The closed 2.5D solid of the roof polygons among ``polygons`` standing on height ``ground``.

    ``tolerance`` is the largest gap closed between roof outlines (snapping's r_max); ``points``
    (N, 3) decide which plane a cell belongs to where roof polygons overlap, counting those within
    SUPPORT_BAND x ``noise``. Roof faces are objects ``polygon_<i>`` (i: the position in
    ``polygons``), grouped by ``labels[i]``; walls and the ground are new objects.
    """
    if not (np.isfinite(tolerance) and tolerance > 0):
        raise SnapwrightError(f"must be a positive length, got {tolerance}", "tolerance")
    if not np.isfinite(ground):
        raise SnapwrightError(f"must be a finite height, got {ground}", "ground")
    band = SUPPORT_BAND * noise if noise > 0 else tolerance / 20
    roofs, regions = roof_regions(polygons, tolerance, points, band)
    if not roofs:
        raise SnapwrightError("no roof polygon (every polygon is vertical or has no area seen from above), "
                              "so there is nothing to stand on the ground", "polygons")
    if not regions:
        raise SnapwrightError("the roof polygons cover no area seen from above", "polygons")
    partition = _Partition(regions, roofs, tolerance)
    partition.align_ridges(tolerance)
    partition.separate_touching_wedges(tolerance)
    partition.split_crossings()
    partition.insert_columns_on_edges()   # moved corners may have come to lie on other edges
    if not partition.rings:
        raise SnapwrightError("the roof polygons are narrower than the weld distance everywhere", "polygons")
    return partition.solid(min(ground, partition.lowest_roof()), labels)


class _Partition:
    """The regions as rings of shared corners (columns), lifted onto their roof planes."""

    def __init__(self, regions: list[tuple[int, shapely.Polygon]], roofs: list[Roof], tolerance: float):
        self.roofs = [roofs[r] for r, _ in regions]
        self.eps = WELD * tolerance
        rings_xy = [[np.asarray(ring.coords)[:-1] for ring in (shape.exterior, *shape.interiors)]
                    for _, shape in regions]
        flat = np.concatenate([r for rings in rings_xy for r in rings])
        pairs = cKDTree(flat).query_pairs(self.eps, output_type="ndarray")
        cluster = connected_labels(len(flat), pairs)
        count = int(cluster.max()) + 1
        self.xy = np.zeros((count, 2))
        np.add.at(self.xy, cluster, flat)
        self.xy /= np.bincount(cluster, minlength=count)[:, None]
        self.rings: list[list[list[int]]] = []   # per region: exterior then holes, as column ids
        start = 0
        for rings in rings_xy:
            ids = []
            for ring in rings:
                ids.append(drop_cyclic_repeats(cluster[start:start + len(ring)].tolist()))
                start += len(ring)
            self.rings.append([r for r in ids if len(r) >= 3])
        self.insert_columns_on_edges()

    def insert_columns_on_edges(self) -> None:
        """Every column lying on a ring's edge becomes a corner of that ring (no T-junctions)."""
        tree = cKDTree(self.xy)
        for rings in self.rings:
            for k, ring in enumerate(rings):
                result = []
                for a, b in zip(ring, ring[1:] + ring[:1]):
                    result.append(a)
                    pa, pb = self.xy[a], self.xy[b]
                    along = pb - pa
                    length = float(np.hypot(*along))
                    near = tree.query_ball_point((pa + pb) / 2, length / 2 + self.eps)
                    on = []
                    for c in near:
                        t = float((self.xy[c] - pa) @ along) / max(length ** 2, 1e-300)
                        off = abs(_cross(along, self.xy[c] - pa)) / max(length, 1e-300)
                        if c not in (a, b) and off <= self.eps and 0 < t < 1:
                            on.append((t, c))
                    result.extend(c for _, c in sorted(on))
                rings[k] = drop_cyclic_repeats(result)
        self._untangle()

    def _untangle(self) -> None:
        """Rings that pass a column twice (where a sliver narrower than the weld distance became a
        line) split into simple loops: loops out and back along a line vanish, a second outer loop
        becomes a region of its own with the holes inside it. A region's edge passed both ways
        (its hole welded onto its outer ring along a sliver) is no boundary and goes."""
        rings_now, roofs_now = [], []
        for roof, rings in zip(self.roofs, self.rings):
            loops = [loop for ring in _without_opposite_edges(rings, self.xy) for loop in _simple_loops(ring)]
            area = [signed_area(self.xy[loop]) for loop in loops]
            holes = [loop for loop, a in zip(loops, area) if a < -self.eps ** 2]
            for outer in (loop for loop, a in zip(loops, area) if a > self.eps ** 2):
                shape = shapely.Polygon(self.xy[outer])
                inside = [h for h in holes if shape.contains(shapely.Polygon(self.xy[h]).representative_point())]
                rings_now.append([outer] + inside)
                roofs_now.append(roof)
        self.rings, self.roofs = rings_now, roofs_now

    def _edges(self) -> dict[tuple[int, int], int]:
        """Directed edge (a, b) -> the region on its left."""
        left = {}
        for region, rings in enumerate(self.rings):
            for ring in rings:
                for a, b in zip(ring, ring[1:] + ring[:1]):
                    left[(a, b)] = region
        return left

    def _regions_at(self) -> dict[int, set[int]]:
        at: dict[int, set[int]] = {}
        for region, rings in enumerate(self.rings):
            for ring in rings:
                for c in ring:
                    at.setdefault(c, set()).add(region)
        return at

    def height(self, region: int, column: int) -> float:
        return float(self.roofs[region].height(self.xy[column])[0])

    def lowest_roof(self) -> float:
        return min(self.height(r, c) for r, rings in enumerate(self.rings) for ring in rings for c in ring)

    def align_ridges(self, tolerance: float) -> None:
        """Corners where planes of neighbouring regions are within RIDGE_BAND x tolerance in height
        move (the least distance) to where those planes meet, so they share the corner exactly."""
        band = RIDGE_BAND * tolerance
        shortest = np.full(len(self.xy), np.inf)
        for (a, b) in self._edges():
            length = float(np.hypot(*(self.xy[b] - self.xy[a])))
            shortest[a], shortest[b] = min(shortest[a], length), min(shortest[b], length)
        for column, regions in self._regions_at().items():
            if len(regions) < 2:
                continue
            order = sorted(regions, key=lambda r: self.height(r, column))
            rows, rhs = [], []
            for lower, upper in zip(order, order[1:]):
                if self.height(upper, column) - self.height(lower, column) > band:
                    continue
                # z_upper(p) = z_lower(p): (g_u - g_l) . p = h_l - h_u with z_r(p) = h_r + g_r . p
                gu, hu = self._gradient(upper)
                gl, hl = self._gradient(lower)
                rows.append(gu - gl)
                rhs.append(hl - hu)
            if not rows:
                continue
            matrix, target = np.array(rows), np.array(rhs)
            step = np.linalg.pinv(matrix) @ (target - matrix @ self.xy[column])
            if np.hypot(*step) <= min(MOVE_SHARE * shortest[column], tolerance / 2):
                self.xy[column] += step

    def _gradient(self, region: int) -> tuple[np.ndarray, float]:
        roof = self.roofs[region]
        return -roof.normal[:2] / roof.normal[2], roof.offset / roof.normal[2]

    def _wedges(self, column: int) -> list[tuple[float, int, int, int]]:
        """The regions' corners at ``column`` counter-clockwise: (angle, region, previous column,
        next column) per ring passage; a region lies left of previous -> column -> next."""
        wedges = []
        for region, rings in enumerate(self.rings):
            for ring in rings:
                for k, c in enumerate(ring):
                    if c == column:
                        before, after = ring[k - 1], ring[(k + 1) % len(ring)]
                        direction = self.xy[after] - self.xy[column]
                        wedges.append((math.atan2(direction[1], direction[0]), region, before, after))
        return sorted(wedges)

    def _sectors(self, column: int) -> list[tuple[int | None, tuple | None]]:
        """Around ``column`` counter-clockwise: (region, wedge) per corner, (None, None) per gap."""
        wedges = self._wedges(column)
        sectors = []
        for k, wedge in enumerate(wedges):
            sectors.append((wedge[1], wedge))
            following = wedges[(k + 1) % len(wedges)]
            if following[3] != wedge[2]:
                sectors.append((None, None))   # the outside between this corner's end and the next
        return sectors

    def _extrema(self, column: int) -> list[int]:
        """Positions in :meth:`_sectors` of corners higher (or lower) than both neighbours where the
        heights around the column rise and fall more than once, else []."""
        sectors = self._sectors(column)
        z = [-np.inf if r is None else self.height(r, column) for r, _ in sectors]
        n = len(z)
        if n < 4:
            return []
        steps = [np.sign(z[(k + 1) % n] - z[k]) if abs(z[(k + 1) % n] - z[k]) > self.eps else 0 for k in range(n)]
        steps = [s for s in steps if s]
        changes = sum(1 for k in range(len(steps)) if steps[k] != steps[k - 1])
        if changes <= 2:
            return []
        return [k for k in range(n) if sectors[k][0] is not None
                and (z[k] - z[k - 1]) * (z[k] - z[(k + 1) % n]) > 0]

    def separate_touching_wedges(self, tolerance: float) -> None:
        """Columns where the heights around rise and fall twice or more (a low roof's corner
        between two higher ones on the outline) would give a vertical edge four walls: there, the
        corner of such a roof is cut off and given to its neighbour, until each column is simple."""
        column = 0
        while column < len(self.xy):
            extrema = self._extrema(column)
            if not extrema:
                column += 1
                continue
            sectors = self._sectors(column)
            # the narrowest extremal corner changes the shape least
            k = min(extrema, key=lambda k: self._angle(column, sectors[k][1]))
            self._cut_corner(column, sectors[k][1], sectors[k - 1][0], sectors[(k + 1) % len(sectors)][0], tolerance)

    def _angle(self, column: int, wedge) -> float:
        _, _, before, after = wedge
        a, b = self.xy[after] - self.xy[column], self.xy[before] - self.xy[column]
        return math.atan2(_cross(a, b), float(a @ b)) % (2 * math.pi)

    def _cut_corner(self, column: int, wedge, clockwise: int | None, counter: int | None, tolerance: float) -> None:
        """The triangle at ``column`` of the corner ``wedge`` goes to a neighbouring region: the one
        across its next edge (``clockwise`` in angle order) or across its previous edge (``counter``),
        whichever is nearer in height; with neither (a corner between two gaps), to the outside."""
        _, region, before, after = wedge
        xy = self.xy[column]
        reach = min(PINCH_FILL * tolerance, 0.25 * float(np.hypot(*(self.xy[before] - xy))),
                    0.25 * float(np.hypot(*(self.xy[after] - xy))))
        on_before = xy + reach * (self.xy[before] - xy) / np.hypot(*(self.xy[before] - xy))
        on_after = xy + reach * (self.xy[after] - xy) / np.hypot(*(self.xy[after] - xy))
        self.xy = np.vstack([self.xy, on_before, on_after])
        b, a = len(self.xy) - 2, len(self.xy) - 1
        z = self.height(region, column)
        options = [r for r in (clockwise, counter) if r is not None]
        # the region itself: before -> column -> after becomes before -> b -> a -> after
        self._replace(region, [before, column, after], [before, b, a, after])
        if not options:
            return   # a corner between two gaps: the triangle is left outside
        recipient = min(options, key=lambda r: abs(self.height(r, column) - z))
        if recipient == clockwise:
            # the triangle joins the region across column -> after
            self._replace(recipient, [after, column], [after, a, b, column])
            if counter is not None:
                self._replace(counter, [column, before], [column, b, before])
        else:
            self._replace(recipient, [column, before], [column, a, b, before])
            if clockwise is not None:
                self._replace(clockwise, [after, column], [after, a, column])

    def _replace(self, region: int, old: list[int], new: list[int]) -> None:
        """In ``region``'s rings, the run of columns ``old`` (cyclically) becomes ``new``."""
        for k, ring in enumerate(self.rings[region]):
            n = len(ring)
            for start in range(n):
                if all(ring[(start + i) % n] == old[i] for i in range(len(old))):
                    rotated = ring[start:] + ring[:start]
                    self.rings[region][k] = new + rotated[len(old):]
                    return
        raise SnapwrightError(f"region {region} of the partition does not pass columns {old}", "polygons")

    def split_crossings(self) -> None:
        """A partition edge whose two planes cross along it gets a corner where they cross."""
        left = self._edges()
        splits: dict[tuple[int, int], int] = {}
        for (a, b), region in left.items():
            other = left.get((b, a))
            if other is None or (b, a) in splits or a > b:
                continue
            da = self.height(region, a) - self.height(other, a)
            db = self.height(region, b) - self.height(other, b)
            if da * db < 0 and min(abs(da), abs(db)) > self.eps:
                t = da / (da - db)
                self.xy = np.vstack([self.xy, self.xy[a] + t * (self.xy[b] - self.xy[a])])
                splits[(a, b)] = len(self.xy) - 1
        if not splits:
            return
        for rings in self.rings:
            for k, ring in enumerate(rings):
                result = []
                for a, b in zip(ring, ring[1:] + ring[:1]):
                    result.append(a)
                    middle = splits.get((a, b), splits.get((b, a)))
                    if middle is not None:
                        result.append(middle)
                rings[k] = result

    def solid(self, ground: float, labels: list[str] | None) -> RoofPrisms:
        """The closed mesh: roof faces, walls with every height at their ends, the ground face."""
        left = self._edges()
        outline = [(a, b) for (a, b) in left if (b, a) not in left]
        corners = _Corners(self, ground, {c for edge in outline for c in edge})
        faces, groups, objects = [], [], []
        for region, rings in enumerate(self.rings):
            ids = [[corners.at(region, c) for c in ring] for ring in rings]
            roof = self.roofs[region]
            for face in _roof_faces(ids, [self.xy[ring] for ring in rings]):
                faces.append(face)
                groups.append(labels[roof.index] if labels and labels[roof.index] else "roof")
                objects.append(f"polygon_{roof.index}")
        walls = _walls(self, left, corners)
        vertices = np.array(corners.positions)
        loops = _outline_loops(outline, self.xy)
        grounds = ground_faces(vertices, [[corners.at(None, c) for c in loop] for loop in loops])
        faces += walls + grounds
        groups += ["wall"] * len(walls) + ["ground"] * len(grounds)
        objects += [f"wall_{k}" for k in range(len(walls))] + ["ground"] * len(grounds)
        # faces whose rings touch themselves (a hole welded onto its outer ring) hold runs like
        # a -> b -> a whose sides cancel: each face is split into its simple loops (the zero-area
        # triangles of in-line vertices geometry.conforming_triangles already drops)
        pieces = [(loop, g, o) for face, g, o in zip(faces, groups, objects) for loop in _simple_loops(face.tolist())]
        mesh = PolygonMesh(vertices, [np.asarray(p, dtype=np.int64) for p, _, _ in pieces],
                           [g for _, g, _ in pieces], [o for _, _, o in pieces])
        return RoofPrisms(mesh, ground, len(walls))


class _Corners:
    """The solid's vertices: one per column and height (heights within the weld distance are one),
    the regions' roof corners and, on the outline, the ground corners."""

    def __init__(self, partition: _Partition, ground: float, outline: set[int]):
        self.positions: list[np.ndarray] = []
        self.column: dict[int, list[tuple[float, int]]] = {}   # column -> (height, vertex), ascending
        self.corner: dict[tuple[int | None, int], int] = {}     # (region or None: ground, column) -> vertex
        for region, rings in enumerate(partition.rings):
            for ring in rings:
                for c in ring:
                    self.corner[(region, c)] = self._vertex(partition, c, partition.height(region, c))
        for c in outline:
            self.corner[(None, c)] = self._vertex(partition, c, ground)
        for at in self.column.values():
            at.sort()

    def _vertex(self, partition: _Partition, column: int, z: float) -> int:
        at = self.column.setdefault(column, [])
        for height, vertex in at:
            if abs(height - z) <= partition.eps:
                return vertex
        self.positions.append(np.array([*partition.xy[column], z]))
        at.append((z, len(self.positions) - 1))
        return len(self.positions) - 1

    def at(self, region: int | None, column: int) -> int:
        return self.corner[(region, column)]

    def z(self, vertex: int) -> float:
        return float(self.positions[vertex][2])

    def between(self, column: int, low: int, high: int) -> list[int]:
        """The vertices of ``column`` from ``low`` up to ``high`` (both included)."""
        bottom, top = self.z(low), self.z(high)
        return [v for z, v in self.column[column] if bottom <= z <= top]


def _simple_loops(ring: list[int]) -> list[list[int]]:
    """A ring of ids that passes some id twice, cut there into loops that do not (loops of fewer
    than three ids, i.e. runs out and back, dropped)."""
    loops, stack, position = [], [], {}
    for c in ring:
        if c in position:
            k = position[c]
            loops.append(stack[k:])
            for dropped in stack[k + 1:]:
                del position[dropped]
            del stack[k + 1:]
        else:
            position[c] = len(stack)
            stack.append(c)
    return [loop for loop in loops + [stack] if len(loop) >= 3]


def _without_opposite_edges(rings: list[list[int]], xy: np.ndarray) -> list[list[int]]:
    """One region's rings with the edges it passes in both directions left out, chained again
    (the sharpest left turn at a column passed twice, as for the outline); unchanged without such edges."""
    edges = [(a, b) for ring in rings for a, b in zip(ring, ring[1:] + ring[:1])]
    passed = set(edges)
    if not any((b, a) in passed for a, b in edges):
        return rings
    return _outline_loops([(a, b) for a, b in edges if (b, a) not in passed], xy)


def _roof_faces(ids: list[list[int]], rings_xy: list[np.ndarray]) -> list[np.ndarray]:
    ids = [drop_cyclic_repeats(r) for r in ids]
    if len(ids) == 1:
        return [np.asarray(ids[0], dtype=np.int64)]
    flat = np.concatenate(rings_xy)
    every = np.concatenate([np.asarray(r) for r in ids])
    ends = np.cumsum([len(r) for r in rings_xy]).tolist()
    return [every[piece] for piece in convex_pieces(flat, ends)]


def _walls(partition: _Partition, left: dict[tuple[int, int], int], corners: _Corners) -> list[np.ndarray]:
    """Vertical faces on every partition and outline edge where the two sides differ in height.

    A wall on an edge runs along its lower side's corners at the bottom and its upper side's at
    the top, and takes at each end every corner in between that other faces have there. Walls of
    collinear edges meeting at a column that no third wall uses, with the same bottom and top
    corner there and nothing in between, are one wall (a gable end across its ridge).
    """
    # each edge once as (start, end, upper side, lower side) with its upper side on the left;
    # None is the ground beyond the outline
    pieces: list[tuple[int, int, int | None, int | None]] = []
    for (a, b), region in left.items():
        other = left.get((b, a))
        if other is not None and a > b:
            continue
        if corners.at(region, a) == corners.at(other, a) and corners.at(region, b) == corners.at(other, b):
            continue   # the two sides meet along the whole edge: no wall
        rise = sum(corners.z(corners.at(region, c)) - corners.z(corners.at(other, c)) for c in (a, b))
        pieces.append((a, b, region, other) if rise > 0 else (b, a, other, region))
    touching: dict[int, int] = {}
    starting: dict[int, tuple] = {}
    for piece in pieces:
        touching[piece[0]] = touching.get(piece[0], 0) + 1
        touching[piece[1]] = touching.get(piece[1], 0) + 1
        starting[piece[0]] = piece

    def ends(piece, column: int) -> tuple[int, int]:
        return corners.at(piece[3], column), corners.at(piece[2], column)

    def successor(piece):
        """The piece whose wall continues ``piece``'s across its end column, or None."""
        column = piece[1]
        following = starting.get(column)
        if following is None or touching[column] != 2 or ends(piece, column) != ends(following, column):
            return None
        a, b, c = (partition.xy[k] for k in (piece[0], column, following[1]))
        off = abs(_cross(c - a, b - a)) / max(float(np.hypot(*(c - a))), 1e-300)
        straight = off <= partition.eps and float((b - a) @ (c - b)) > 0
        return following if straight and len(corners.between(column, *ends(piece, column))) == 2 else None

    predecessor = {}
    for piece in pieces:
        if (following := successor(piece)) is not None:
            predecessor[following] = piece
    walls, used = [], set()
    for piece in pieces:
        if piece in used:
            continue
        first = piece
        while first in predecessor and predecessor[first] is not piece:
            first = predecessor[first]
        run = [first]
        while (following := successor(run[-1])) is not None and following is not first:
            run.append(following)
        used.update(run)
        for stretch in _straight_stretches(run, partition.xy, partition.eps):
            columns = [stretch[0][0]] + [p[1] for p in stretch]
            bottom = [corners.at(stretch[0][3], columns[0])] + [corners.at(p[3], p[1]) for p in stretch]
            top = [corners.at(stretch[0][2], columns[0])] + [corners.at(p[2], p[1]) for p in stretch]
            rising = corners.between(columns[-1], bottom[-1], top[-1])
            falling = corners.between(columns[0], bottom[0], top[0])[::-1]
            ring = drop_cyclic_repeats(bottom + rising + top[::-1] + falling)
            if len(set(ring)) >= 3:
                walls.append(np.asarray(ring, dtype=np.int64))
    return walls


def _straight_stretches(run: list[tuple], xy: np.ndarray, eps: float) -> list[list[tuple]]:
    """The run of wall pieces cut into stretches whose columns all lie within ``eps`` of the line
    through the stretch's ends: each piece continues the last one straight, but a very short
    piece between two slightly turned ones passes that test while the wall bends (city3d
    building_30: 2.8 degrees across a 1 mm piece), and a bent wall opens the project."""
    stretches, current = [], [run[0]]
    for piece in run[1:]:
        start, end = xy[current[0][0]], xy[piece[1]]
        along = end - start
        length = max(float(np.hypot(*along)), 1e-300)
        inner = xy[[p[1] for p in current]]
        off = np.abs(along[0] * (inner[:, 1] - start[1]) - along[1] * (inner[:, 0] - start[0])) / length
        if off.max() <= eps:
            current.append(piece)
        else:
            stretches.append(current)
            current = [piece]
    return stretches + [current]


def _outline_loops(outline: list[tuple[int, int]], xy: np.ndarray) -> list[list[int]]:
    """The outline edges (region on the left) chained into loops; where the footprint touches
    itself at a corner, the sharpest left turn keeps each loop around one piece."""
    leaving: dict[int, list[int]] = {}
    for a, b in outline:
        leaving.setdefault(a, []).append(b)
    loops = []
    remaining = set(outline)
    while remaining:
        a, b = min(remaining)
        loop, edge = [a], (a, b)
        while True:
            remaining.discard(edge)
            prev, here = edge
            if here == loop[0]:
                loops.append(loop)
                break
            loop.append(here)
            options = [c for c in leaving.get(here, []) if (here, c) in remaining]
            if not options:
                break   # not a loop: no ground face, and the solid stays open there
            incoming = xy[here] - xy[prev]
            edge = (here, max(options, key=lambda c: _turn(incoming, xy[c] - xy[here])))
    return [loop for loop in loops if len(loop) >= 3]


def _turn(incoming: np.ndarray, outgoing: np.ndarray) -> float:
    """Signed angle from ``incoming`` to ``outgoing``: positive turns left."""
    return math.atan2(_cross(incoming, outgoing), float(incoming @ outgoing))


def close_airborne(soup, mesh: PolygonMesh, ground: float, tolerance: float, points: np.ndarray | None,
                   noise: float) -> RoofPrisms | None:
    """The 2.5D solid of a snapped soup where it is better than ``mesh`` (the snapped and
    extruded model): ``mesh`` is open, its roofs stand over each other, it closes only with bent
    faces, or a crack between roofs became a courtyard. None where ``mesh`` stays: it is a closed,
    planar height field already, or the soup has no roof, or the 2.5D solid is not closed either."""
    bent = bent_faces(mesh, BENT * tolerance)
    # a roof corner below the ground that extrusion chose folds the wall there: a project opens
    below = min((mesh.vertices[f][:, 2].min() for f, name in zip(mesh.faces, mesh.objects)
                 if name.startswith("polygon_")), default=np.inf) < ground - BENT * tolerance
    if points is not None and len(points) > 1:
        # r_max grows with the cloud's diagonal: over a block of buildings it would join them all
        tolerance = min(tolerance, GAP_SPACINGS * mean_spacing(points))
    if closed_by_index(mesh) and not (stacked_roofs(mesh) or bent or below or cracked_ground(mesh, tolerance)):
        return None
    labels = [label or f"segment_{segment}" for label, segment in zip(soup.labels, soup.segments)]
    try:
        prisms = roof_prisms(soup.to_polygons(), ground, tolerance, points, noise, labels)
    except SnapwrightError:
        return None
    return prisms if closed_by_index(prisms.mesh) else None


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    """The z component of a x b for 2D vectors."""
    return float(a[0] * b[1] - a[1] * b[0])
