"""The outer surface of a union of convex parts, with openings cut into its walls.

Each part's face keeps what lies outside every other part: the cross-section
of another part with the face's plane is cut away when that part crosses the
plane or touches the face from the other side (a contact: interior to the
union); where two faces coincide facing the same way, the later part's copy
goes.  Openings (windows, doors) then cut a hole into their wall and add the
recessed pane and its reveals.  Faces with holes are split into hole-free
strips, since OBJ and most CAD faces have no holes, and the result is welded
and made conforming (no T-junctions), so it is a closed polygon model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon, box as rectangle
from shapely.geometry.polygon import orient

from snapwright.geometry import conform, hole_free, plane_frame, weld
from snapwright.io.mesh import PolygonMesh
from snapwright.synth.parts import EPS, ConvexPart

_FAR = 1e4  # metres: half the size of the square every cross-section starts from


@dataclass
class Piece:
    """A planar region of the surface in its plane's 2D frame."""

    normal: np.ndarray
    offset: float
    label: str
    region: shapely.Geometry  # Polygon or MultiPolygon in (u, v) coordinates

    @property
    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        u, v = plane_frame(self.normal)
        return self.normal * self.offset, u, v

    def to_2d(self, points: np.ndarray) -> np.ndarray:
        origin, u, v = self.frame
        return np.column_stack([(points - origin) @ u, (points - origin) @ v])

    def to_3d(self, flat: np.ndarray) -> np.ndarray:
        origin, u, v = self.frame
        return origin + flat[:, :1] * u + flat[:, 1:2] * v


@dataclass(frozen=True)
class Opening:
    """A rectangular window or door in a vertical wall.

    centre: (3,) point on the wall plane; normal: the wall's outward normal;
    width and height in metres; depth: how far the pane is set back.
    """

    centre: np.ndarray
    normal: np.ndarray
    width: float
    height: float
    depth: float
    label: str


def union_pieces(parts: list[ConvexPart]) -> list[Piece]:
    """The faces of every part, less what other parts cover (see the module docstring)."""
    pieces = []
    for index, part in enumerate(parts):
        for face in part.faces:
            piece = Piece(face.normal, face.offset, face.label, Polygon())
            region = Polygon(piece.to_2d(face.ring))
            for other_index, other in enumerate(parts):
                if other_index == index:
                    continue
                covered = _covered(piece, other, later=index > other_index)
                if covered is not None:
                    region = region.difference(covered)
            piece.region = _polygons_only(region)
            if piece.region.area > 1e-6:
                pieces.append(piece)
    return pieces


def _covered(piece: Piece, part: ConvexPart, later: bool) -> Polygon | None:
    """The part's cross-section with the piece's plane where it removes surface, else None."""
    origin, u, v = piece.frame
    polygon = np.array([[-_FAR, -_FAR], [_FAR, -_FAR], [_FAR, _FAR], [-_FAR, _FAR]])
    touching = None
    for h in part.halfspaces:
        a, b, c = h.normal @ u, h.normal @ v, h.offset - h.normal @ origin
        if abs(a) < 1e-9 and abs(b) < 1e-9:      # parallel to the plane
            if c < -EPS:
                return None                       # the plane misses the part
            if c <= EPS:
                touching = "flush" if h.normal @ piece.normal > 0 else "contact"
            continue
        polygon = _clip(polygon, a, b, c)
        if len(polygon) < 3:
            return None
    if touching == "flush" and not later:
        return None
    section = Polygon(polygon)
    return section if section.area > 1e-9 else None


def _clip(polygon: np.ndarray, a: float, b: float, c: float) -> np.ndarray:
    """Sutherland-Hodgman: the part of a convex polygon with a x + b y <= c."""
    out = []
    value = polygon @ np.array([a, b]) - c
    for i in range(len(polygon)):
        j = (i + 1) % len(polygon)
        if value[i] <= 0:
            out.append(polygon[i])
        if (value[i] < 0) != (value[j] < 0) and value[i] != value[j]:
            t = value[i] / (value[i] - value[j])
            out.append(polygon[i] + t * (polygon[j] - polygon[i]))
    return np.array(out).reshape(-1, 2)


GRID = 1e-6  # metres: regions are snapped to this grid, which removes zero-width slivers


def _polygons_only(geometry: shapely.Geometry) -> shapely.Geometry:
    geometry = shapely.set_precision(geometry, GRID)
    parts = [g for g in getattr(geometry, "geoms", [geometry]) if isinstance(g, Polygon) and g.area > 1e-9]
    return shapely.MultiPolygon(parts) if len(parts) != 1 else parts[0]


def cut_opening(pieces: list[Piece], opening: Opening, margin: float = 0.0) -> list[np.ndarray] | None:
    """Cut ``opening`` into the wall piece that holds it with ``margin`` to spare.

    Returns the 3D rings of the recessed pane and its four reveals, or None
    (and changes nothing) when no wall piece holds the opening.
    """
    normal = np.asarray(opening.normal, dtype=np.float64)
    for piece in pieces:
        if piece.label != "wall" or piece.normal @ normal < 1 - 1e-9 or \
                abs(piece.normal @ opening.centre - piece.offset) > 1e3 * EPS:
            continue
        cu, cv = piece.to_2d(np.asarray(opening.centre, dtype=np.float64)[None])[0]
        hole = rectangle(cu - opening.width / 2, cv - opening.height / 2, cu + opening.width / 2, cv + opening.height / 2)
        if not piece.region.contains(hole.buffer(margin, join_style="mitre")):
            continue
        piece.region = _polygons_only(piece.region.difference(hole))
        corners = piece.to_3d(np.asarray(orient(hole, 1.0).exterior.coords)[:-1])
        pane = corners - opening.depth * normal
        rings = [pane]
        if opening.depth > 0:
            for i in range(4):
                j = (i + 1) % 4
                rings.append(np.array([corners[i], corners[j], pane[j], pane[i]]))
        return rings
    return None


def surface_mesh(pieces: list[Piece], extra: list[tuple[np.ndarray, str]]) -> PolygonMesh:
    """Pieces and extra 3D rings (with labels) as one welded, conforming polygon mesh."""
    rings = list(extra)
    for piece in pieces:
        for polygon in hole_free(piece.region):
            flat = np.asarray(orient(polygon.simplify(0), 1.0).exterior.coords)[:-1]
            rings.append((piece.to_3d(flat), piece.label))
    vertices = np.concatenate([ring for ring, _ in rings])
    faces, start = [], 0
    for ring, _ in rings:
        faces.append(np.arange(start, start + len(ring)))
        start += len(ring)
    labels = [label for _, label in rings]
    counters: dict[str, int] = {}
    objects = []
    for label in labels:
        counters[label] = counters.get(label, 0) + 1
        objects.append(f"{label}_{counters[label]}")
    mesh = weld(PolygonMesh(vertices, faces, labels, objects), 10 * GRID)
    return conform(mesh, 10 * GRID)[0]
