"""Unfolding a closed model into flat pieces with glue tabs: cut patterns for paper models.

:func:`unfold` cuts the surface along a spanning forest of its face dual (faces are the parts,
dual edges the mesh edges two parts share) and lays every tree out flat: each face is turned
about its shared edge into its neighbour's plane, which in 2D is the rigid motion that maps the
face's own copy of the edge onto the neighbour's. The forest is grown greedily, longest shared
edge first (long folds make sturdy models and short cuts), and a face that would overlap the
faces already in its piece is not attached there; it waits for another neighbour or starts a new
piece. Growth is repeated from several root faces and the result with the fewest pieces is kept.

Every face is drawn seen from outside (its exterior ring counter-clockwise), so the pattern is
printed on the side that ends up outside. Shared edges that end up apart are cut edges, and one
of their two sides carries a trapezoid glue tab. :func:`write_pattern` lays the pieces out in
rows and writes SVG or DXF.
"""

from __future__ import annotations

import heapq
import itertools
import os
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import shapely
from shapely.geometry import Polygon

from snapwright.errors import SnapwrightError
from snapwright.export.scene import Building, Part, outward_normal

TAB_FRACTION = 0.12         # tab height x its edge's length (both slants 4 need < 0.125)
TAB_CAP = 0.02              # tab height at most this x the building's diagonal
TAB_SHRINK = (1.0, 0.5, 0.25, 0.125)   # tab sizes tried, largest first, before a tab is dropped
TAB_SLANTS = ((1.0, 1.0), (4.0, 1.0), (1.0, 4.0), (4.0, 4.0))   # set-backs of the ends: 45, 14 degrees
MAX_ROOTS = 24              # root faces tried (the largest ones)
AREA_TOLERANCE = 1e-9       # x diagonal squared: overlaps smaller than this are touching
LENGTH_TOLERANCE = 1e-6     # x diagonal: corners closer than this coincide

Transform = tuple[np.ndarray, np.ndarray]   # rotation (2, 2) and translation (2,): p -> R p + t


@dataclass(frozen=True)
class Edge:
    """A mesh edge two parts share: (a, b) runs along ``left``'s ring, (b, a) along ``right``'s."""

    a: int
    b: int
    left: int
    right: int
    length: float


@dataclass
class Fold:
    edge: Edge
    segment: np.ndarray      # (2, 2) ends in the piece's frame
    angle: float             # degrees the paper turns; > 0 mountain (a convex edge), < 0 valley


@dataclass
class Cut:
    part: int                # the face whose boundary it is
    segment: np.ndarray      # (2, 2) ends, in the face's ring direction
    edge: Edge | None        # the shared edge; None on an open model's boundary


@dataclass
class Tab:
    edge: Edge
    part: int                # the face whose cut edge carries it
    polygon: Polygon         # A, B, then the two outer corners


@dataclass
class Piece:
    """One connected flat piece: its faces (one per part, in one 2D frame), folds, cuts and tabs."""

    part_ids: list[int]
    faces: list[Polygon]
    folds: list[Fold] = field(default_factory=list)
    cuts: list[Cut] = field(default_factory=list)
    tabs: list[Tab] = field(default_factory=list)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(min x, min y, max x, max y) of the faces and tabs."""
        return tuple(shapely.total_bounds(self.faces + [t.polygon for t in self.tabs]).tolist())


@dataclass
class _Surface:
    """What unfolding needs of a building: faces in their own 2D frames and the shared edges."""

    building: Building
    flats: dict[int, dict[int, np.ndarray]]       # part -> welded id -> 2D corner, seen from outside
    edges: list[Edge]
    neighbours: dict[int, list[Edge]]
    sides: dict[tuple[int, int, int], Edge]       # (part, a, b) along its ring -> the shared edge
    diagonal: float


def unfold(building: Building) -> list[Piece]:
    """The building's surface cut into non-overlapping flat pieces, with glue tabs.

    Of the roots tried, the one giving the fewest pieces wins, then the one leaving the fewest
    cut edges without a tab (where both sides of a cut lie snug against other faces).
    """
    if not building.parts:
        raise SnapwrightError("the model has no polygons to unfold", building.name)
    surface = _surface(building)
    best: list[Piece] | None = None
    best_score = (len(building.parts) + 1, 0)
    for root in sorted(building.parts, key=building.area, reverse=True)[:MAX_ROOTS]:
        groups, placed, joined = _grow(surface, root.id)
        if len(groups) > best_score[0]:
            continue
        pieces = [_piece(surface, group, placed, joined) for group in groups]
        _add_tabs(surface, pieces)
        score = (len(pieces), _untabbed(pieces))
        if best is None or score < best_score:
            best, best_score = pieces, score
        if best_score == (1, 0):
            break
    return best


def _untabbed(pieces: list[Piece]) -> int:
    cut = {c.edge for piece in pieces for c in piece.cuts if c.edge is not None}
    return len(cut) - sum(len(piece.tabs) for piece in pieces)


def _surface(building: Building) -> _Surface:
    flats = {part.id: _flat(building, part) for part in building.parts}
    edges = _shared_edges(building)
    neighbours: dict[int, list[Edge]] = {part.id: [] for part in building.parts}
    for edge in edges:
        neighbours[edge.left].append(edge)
        neighbours[edge.right].append(edge)
    sides = {(e.left, e.a, e.b): e for e in edges} | {(e.right, e.b, e.a): e for e in edges}
    diagonal = float(np.linalg.norm(np.ptp(building.vertices, axis=0)))
    return _Surface(building, flats, edges, neighbours, sides, max(diagonal, 1e-300))


def _flat(building: Building, part: Part) -> dict[int, np.ndarray]:
    """The part's corners in its plane frame, mirrored where that frame looks at it from inside."""
    ids = np.concatenate([np.asarray(ring, dtype=np.int64) for ring in part.rings])
    corners = part.plane.to_2d(building.vertices[ids])
    exterior = corners[:len(part.rings[0])]
    if _signed_area(exterior) < 0:
        corners[:, 1] *= -1
    return {int(i): c for i, c in zip(ids, corners)}


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _ring_edges(part: Part):
    for ring in part.rings:
        for i, a in enumerate(ring):
            yield a, ring[(i + 1) % len(ring)]


def _shared_edges(building: Building) -> list[Edge]:
    """Each edge whose ends follow each other in one part's ring and in reverse in another's."""
    owner: dict[tuple[int, int], int] = {}
    for part in building.parts:
        for directed in _ring_edges(part):
            owner.setdefault(directed, part.id)
    edges = []
    for (a, b), left in owner.items():
        right = owner.get((b, a))
        if right is not None and right != left and a < b:
            length = float(np.linalg.norm(building.vertices[b] - building.vertices[a]))
            edges.append(Edge(a, b, left, right, length))
    return edges


def _grow(surface: _Surface, root: int) -> tuple[list[list[int]], dict[int, Transform], set[Edge]]:
    """Pieces grown from ``root`` first, then from the largest face left: groups, layout, folds."""
    building = surface.building
    order = [root] + [p.id for p in sorted(building.parts, key=building.area, reverse=True) if p.id != root]
    placed: dict[int, Transform] = {}
    groups: list[list[int]] = []
    joined: set[Edge] = set()
    for start in order:
        if start not in placed:
            groups.append(_grow_piece(surface, start, placed, joined))
    return groups, placed, joined


def _grow_piece(surface: _Surface, start: int, placed: dict[int, Transform], joined: set[Edge]) -> list[int]:
    """Prim's algorithm on the dual, longest edge first, skipping faces that would overlap."""
    placed[start] = (np.eye(2), np.zeros(2))
    group, polygons = [start], [_face_polygon(surface, start, placed[start])]
    tolerance = AREA_TOLERANCE * surface.diagonal ** 2
    counter = itertools.count()
    heap: list = []

    def offer(face: int) -> None:
        for edge in surface.neighbours[face]:
            other = edge.right if edge.left == face else edge.left
            if other not in placed:
                heapq.heappush(heap, (-edge.length, next(counter), edge, face, other))

    offer(start)
    while heap:
        _, _, edge, face, other = heapq.heappop(heap)
        if other in placed:
            continue
        transform = _hinge(surface, edge, face, placed[face], other)
        polygon = _face_polygon(surface, other, transform)
        if _overlap(polygon, polygons) > tolerance:
            continue
        placed[other] = transform
        group.append(other)
        polygons.append(polygon)
        joined.add(edge)
        offer(other)
    return group


def _hinge(surface: _Surface, edge: Edge, face: int, transform: Transform, other: int) -> Transform:
    """The rigid motion that lays ``other`` against placed ``face`` along ``edge``."""
    ends = np.array([surface.flats[face][edge.a], surface.flats[face][edge.b]])
    target = _apply(transform, ends)
    source = np.array([surface.flats[other][edge.a], surface.flats[other][edge.b]])
    turn = _direction(target[1] - target[0]) - _direction(source[1] - source[0])
    rotation = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    # centres matched: where the two copies differ in length (corners slightly off their
    # planes) the difference is shared by both ends
    return rotation, target.mean(axis=0) - rotation @ source.mean(axis=0)


def _direction(vector: np.ndarray) -> float:
    return float(np.arctan2(vector[1], vector[0]))


def _apply(transform: Transform, points: np.ndarray) -> np.ndarray:
    rotation, translation = transform
    return points @ rotation.T + translation


def _face_polygon(surface: _Surface, part_id: int, transform: Transform) -> Polygon:
    flat = surface.flats[part_id]
    rings = [_apply(transform, np.array([flat[i] for i in ring])) for ring in surface.building.part(part_id).rings]
    return Polygon(rings[0], rings[1:])


def _overlap(polygon: Polygon, others: list[Polygon]) -> float:
    """The largest area ``polygon`` shares with one of ``others``."""
    if not others:
        return 0.0
    return float(shapely.area(shapely.intersection(polygon, np.array(others, dtype=object))).max())


def _piece(surface: _Surface, group: list[int], placed: dict[int, Transform], joined: set[Edge]) -> Piece:
    members = set(group)
    piece = Piece(group, [_face_polygon(surface, p, placed[p]) for p in group])
    folded = set()
    for edge in surface.edges:
        if edge.left in members and edge.right in members and (edge in joined or _meets(surface, edge, placed)):
            folded.add(edge)
            segment = _segment(surface, edge.left, (edge.a, edge.b), placed)
            piece.folds.append(Fold(edge, segment, _fold_angle(surface.building, edge)))
    for part_id in group:
        for a, b in _ring_edges(surface.building.part(part_id)):
            edge = surface.sides.get((part_id, a, b))
            if edge not in folded:
                piece.cuts.append(Cut(part_id, _segment(surface, part_id, (a, b), placed), edge))
    return piece


def _meets(surface: _Surface, edge: Edge, placed: dict[int, Transform]) -> bool:
    """Whether both copies of ``edge`` landed in the same place (a fold closing a loop of faces)."""
    ends = (edge.a, edge.b)
    gap = _segment(surface, edge.left, ends, placed) - _segment(surface, edge.right, ends, placed)
    return float(np.abs(gap).max()) <= LENGTH_TOLERANCE * surface.diagonal


def _segment(surface: _Surface, part_id: int, ends: tuple[int, int], placed: dict[int, Transform]) -> np.ndarray:
    flat = surface.flats[part_id]
    return _apply(placed[part_id], np.array([flat[ends[0]], flat[ends[1]]]))


def _fold_angle(building: Building, edge: Edge) -> float:
    """Signed angle between the outward normals about the edge: positive where it is convex."""
    left = outward_normal(building, building.part(edge.left))
    right = outward_normal(building, building.part(edge.right))
    along = building.vertices[edge.b] - building.vertices[edge.a]
    along = along / np.linalg.norm(along)
    left, right = left / np.linalg.norm(left), right / np.linalg.norm(right)
    return float(np.degrees(np.arctan2(np.cross(left, right) @ along, left @ right)))


def _add_tabs(surface: _Surface, pieces: list[Piece]) -> None:
    """One tab per cut shared edge, on the side where the largest tab fits beside its piece.

    Tabs are tried largest first with 45 degree sides, then with a steeper side at one or both
    ends (a neighbouring face may meet the edge's end at a shallow angle), then smaller.
    """
    tolerance = AREA_TOLERANCE * surface.diagonal ** 2
    sides = {(cut.part, cut.edge): (piece, cut) for piece in pieces for cut in piece.cuts if cut.edge is not None}
    for edge in sorted({edge for _, edge in sides}, key=lambda e: (-e.length, e.a, e.b)):
        for size, slants, part_id in itertools.product(TAB_SHRINK, TAB_SLANTS, (edge.left, edge.right)):
            piece, cut = sides[(part_id, edge)]
            tab = _tab(surface, cut, size, slants)
            if _overlap(tab.polygon, piece.faces + [t.polygon for t in piece.tabs]) <= tolerance:
                piece.tabs.append(tab)
                break


def _tab(surface: _Surface, cut: Cut, size: float, slants: tuple[float, float]) -> Tab:
    """A trapezoid on the outer side of the cut (faces lie left of their edges); each end's side
    is set back ``slant`` x the tab's height along the edge."""
    start, end = cut.segment
    length = float(np.linalg.norm(end - start))
    along = (end - start) / length
    outward = np.array([along[1], -along[0]])
    height = size * min(TAB_FRACTION * length, TAB_CAP * surface.diagonal)
    corners = [start, end, end + height * (outward - slants[1] * along),
               start + height * (outward + slants[0] * along)]
    return Tab(cut.edge, cut.part, Polygon(corners))


# -- the pattern: pieces side by side on a sheet, in millimetres ---------------------------------

MARGIN_MM = 10.0            # around the sheet
GAP_MM = 6.0                # between pieces
CAPTION_MM = 3.0            # text height of a piece's caption, written above it
LABEL_MM = 2.5              # text height of a face's part id at most
CHARACTER_WIDTH = 0.6       # x text height: a generous width of one character
STROKE_MM = 0.25
MOUNTAIN_DASHES = "2.4 0.8 0.4 0.8"
VALLEY_DASHES = "1.6 0.8"


@dataclass
class Sheet:
    """Where each piece lies: a paper point (mm, y up) is ``factor`` x model point + ``offsets[i]``."""

    factor: float
    offsets: list[np.ndarray]
    width: float
    height: float            # the sheet spans x in [0, width], y in [-height, 0]

    def place(self, index: int, points) -> np.ndarray:
        return self.factor * np.asarray(points, dtype=np.float64).reshape(-1, 2) + self.offsets[index]


def _caption(index: int, piece: Piece) -> str:
    return f"piece {index + 1}: parts {' '.join(str(p) for p in piece.part_ids)}"


def arrange(pieces: list[Piece], scale: float) -> Sheet:
    """The pieces in rows, tallest first, each with its caption above it, none overlapping.

    ``scale`` is paper length per model length (0.01 draws a model in metres at 1:100).
    """
    if not scale > 0:
        raise SnapwrightError("the pattern scale must be positive", "scale")
    if not pieces:
        raise SnapwrightError("there are no pieces to lay out", "pieces")
    factor = 1000.0 * scale
    boxes = [_box(index, piece, factor) for index, piece in enumerate(pieces)]
    sizes = [(box[2] - box[0], box[3] - box[1]) for box in boxes]
    row_width = max(max(w for w, _ in sizes), 1.4 * float(np.sqrt(sum(w * h for w, h in sizes))))
    offsets: list[np.ndarray] = [np.zeros(2)] * len(pieces)
    x, top, row_height, right = MARGIN_MM, -MARGIN_MM, 0.0, 0.0
    for index in sorted(range(len(pieces)), key=lambda i: -sizes[i][1]):
        width, height = sizes[index]
        if x > MARGIN_MM and x + width > MARGIN_MM + row_width:
            x, top, row_height = MARGIN_MM, top - row_height - GAP_MM, 0.0
        offsets[index] = np.array([x - boxes[index][0], top - boxes[index][3]])
        x += width + GAP_MM
        right, row_height = max(right, x - GAP_MM), max(row_height, height)
    return Sheet(factor, offsets, right + MARGIN_MM, -(top - row_height) + MARGIN_MM)


def _box(index: int, piece: Piece, factor: float) -> tuple[float, float, float, float]:
    """The piece's paper bounds with room for its caption above."""
    x0, y0, x1, y1 = (factor * value for value in piece.bounds)
    text_width = CHARACTER_WIDTH * CAPTION_MM * len(_caption(index, piece))
    return x0, y0, max(x1, x0 + text_width), y1 + 0.5 * CAPTION_MM + CAPTION_MM


def write_pattern(pieces: list[Piece], path: str | os.PathLike, scale: float = 0.01) -> None:
    """Write the cut pattern of ``pieces`` to ``path`` as SVG or DXF (by extension), in millimetres.

    Cut lines are solid, folds dashed (mountain folds dash-dot), tabs outlined; a tab's base is a
    fold, so cutting along the cut lines and tab outlines frees each piece with its tabs.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".svg", ".dxf"):
        raise SnapwrightError(f"unknown pattern format {suffix or '(none)'!r}; use .svg or .dxf", path)
    sheet = arrange(pieces, scale)
    try:
        (_write_svg if suffix == ".svg" else _write_pattern_dxf)(pieces, sheet, path)
    except OSError as error:
        raise SnapwrightError(f"cannot write the pattern: {error.strerror or error}", path) from error


@dataclass
class _Drawing:
    """One piece's lines on the sheet, grouped by what one does with them."""

    cuts: list[np.ndarray]
    mountains: list[np.ndarray]
    valleys: list[np.ndarray]
    tabs: list[np.ndarray]                   # (4, 2): the tab's outline from one end to the other
    labels: list[tuple[str, np.ndarray, float]]    # text, centre, height
    caption: tuple[str, np.ndarray]          # text, lower left corner


def _drawing(index: int, piece: Piece, sheet: Sheet) -> _Drawing:
    tabbed = {(tab.part, tab.edge) for tab in piece.tabs}
    cuts = [sheet.place(index, c.segment) for c in piece.cuts if (c.part, c.edge) not in tabbed]
    bases = [sheet.place(index, c.segment) for c in piece.cuts if (c.part, c.edge) in tabbed]
    mountains = [sheet.place(index, f.segment) for f in piece.folds if f.angle > 0] + bases
    valleys = [sheet.place(index, f.segment) for f in piece.folds if f.angle <= 0]
    # a tab's outline: its polygon's corners from the edge's end round to its start
    tabs = [sheet.place(index, np.asarray(t.polygon.exterior.coords)[1:5]) for t in piece.tabs]
    labels = []
    for part_id, face in zip(piece.part_ids, piece.faces):
        centre = sheet.place(index, face.representative_point().coords)[0]
        labels.append((str(part_id), centre, min(LABEL_MM, 0.4 * sheet.factor * float(np.sqrt(face.area)))))
    x0, _, _, y1 = piece.bounds
    corner = sheet.place(index, [x0, y1])[0] + [0.0, 0.5 * CAPTION_MM]
    return _Drawing(cuts, mountains, valleys, tabs, labels, (_caption(index, piece), corner))


def _write_svg(pieces: list[Piece], sheet: Sheet, path: Path) -> None:
    svg = ElementTree.Element("svg", xmlns="http://www.w3.org/2000/svg", version="1.1",
                              width=f"{sheet.width:.3f}mm", height=f"{sheet.height:.3f}mm",
                              viewBox=f"0 0 {sheet.width:.3f} {sheet.height:.3f}")
    line = {"fill": "none", "stroke-width": f"{STROKE_MM}", "stroke-linecap": "round"}
    for index, piece in enumerate(pieces):
        drawing = _drawing(index, piece, sheet)
        group = ElementTree.SubElement(svg, "g", {"class": "piece", "id": f"piece-{index + 1}"})
        ElementTree.SubElement(group, "title").text = _caption(index, piece)
        for kind, segments, extra in (("cut", drawing.cuts, {"stroke": "black"}),
                                      ("fold mountain", drawing.mountains,
                                       {"stroke": "#1f4e9c", "stroke-dasharray": MOUNTAIN_DASHES}),
                                      ("fold valley", drawing.valleys,
                                       {"stroke": "#1f4e9c", "stroke-dasharray": VALLEY_DASHES})):
            if segments:
                ElementTree.SubElement(group, "path", {"class": kind, "d": _svg_path(segments), **line, **extra})
        for outline in drawing.tabs:
            ElementTree.SubElement(group, "polyline", {"class": "tab", "points": _svg_points(outline),
                                                       **line, "stroke": "#2e7d32"})
        text, corner = drawing.caption
        _svg_text(group, text, corner, CAPTION_MM, "start")
        for text, centre, height in drawing.labels:
            _svg_text(group, text, centre - [0.0, 0.35 * height], height, "middle")
    ElementTree.ElementTree(svg).write(path, encoding="utf-8", xml_declaration=True)


def _svg_xy(point: np.ndarray) -> str:
    # the sheet's y runs up, SVG's down: flipping the sign keeps the drawing unmirrored
    return f"{point[0]:.3f},{-point[1]:.3f}"


def _svg_path(segments: list[np.ndarray]) -> str:
    return " ".join(f"M{_svg_xy(s[0])} L{_svg_xy(s[1])}" for s in segments)


def _svg_points(points: np.ndarray) -> str:
    return " ".join(_svg_xy(p) for p in points)


def _svg_text(group, text: str, anchor: np.ndarray, height: float, align: str) -> None:
    x, y = _svg_xy(anchor).split(",")
    element = ElementTree.SubElement(group, "text", {"x": x, "y": y, "font-size": f"{height:.3f}",
                                                     "font-family": "sans-serif", "text-anchor": align})
    element.text = text


def _write_pattern_dxf(pieces: list[Piece], sheet: Sheet, path: Path) -> None:
    import ezdxf
    from ezdxf.enums import TextEntityAlignment

    doc = ezdxf.new("R2010", setup=True)
    doc.header["$INSUNITS"] = 4        # millimetres
    for name, colour, linetype in (("CUT", 1, "Continuous"), ("FOLD", 5, "DASHED"), ("TAB", 3, "Continuous"),
                                   ("TEXT", 7, "Continuous")):
        doc.layers.add(name, color=colour, linetype=linetype)
    space = doc.modelspace()
    for index, piece in enumerate(pieces):
        drawing = _drawing(index, piece, sheet)
        for segment in drawing.cuts:
            space.add_line(*segment.tolist(), dxfattribs={"layer": "CUT"})
        for segment in drawing.mountains:
            space.add_line(*segment.tolist(), dxfattribs={"layer": "FOLD", "linetype": "DASHDOT"})
        for segment in drawing.valleys:
            space.add_line(*segment.tolist(), dxfattribs={"layer": "FOLD"})
        for outline in drawing.tabs:
            space.add_lwpolyline(outline.tolist(), dxfattribs={"layer": "TAB"})
        text, corner = drawing.caption
        space.add_text(text, height=CAPTION_MM, dxfattribs={"layer": "TEXT"}).set_placement(
            corner.tolist(), align=TextEntityAlignment.BOTTOM_LEFT)
        for text, centre, height in drawing.labels:
            space.add_text(text, height=height, dxfattribs={"layer": "TEXT"}).set_placement(
                centre.tolist(), align=TextEntityAlignment.MIDDLE_CENTER)
    doc.saveas(path)
