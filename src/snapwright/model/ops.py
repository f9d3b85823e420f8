"""The edit operations: every one a coarse 2D step on a plane (thesis section 5.6).

An operation reads its JSON arguments, checks them, and writes what it changes through a
:class:`Change`; it returns the polygon ids whose neighbourhood is snapped again afterwards.
Anything it refuses raises :class:`EditError` naming the argument and the reason, before the
model is touched or with the change rolled back by the caller.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Callable

import numpy as np
import shapely
from scipy.cluster.vq import kmeans2
from shapely.geometry.polygon import orient

from snapwright.errors import SnapwrightError
from snapwright.geometry import newell_normal
from snapwright.labels import LABELS
from snapwright.model.model import Change, Model
from snapwright.model.plane import Plane

COPLANAR_SINE = np.sin(np.radians(5.0))   # polygons closer than this in angle (and offset) share a plane


class EditError(SnapwrightError):
    """An edit that cannot be made; ``status`` is the HTTP status the server answers with."""

    def __init__(self, reason: str, source: str | None = None, status: int = 422):
        super().__init__(reason, source)
        self.status = status


@dataclass
class EditContext:
    """What operations need beyond the model: the scale, and the cloud for re-polygonizing."""

    scale: float                                   # r_max: lengths below scale x 1e-6 are degenerate
    points: np.ndarray | None = None               # (N, 3) the cloud
    labels: np.ndarray | None = None               # (N,) segment per point
    polygonize: Callable | None = None             # (plane, points, segment, labels, segments) -> [PlanarPolygon]:
                                                   # labels and segment records after the edit
    fit_plane: Callable | None = None              # (points) -> (normal, offset)
    photos: object | None = None                   # the project's photo.workspace.PhotoWorkspace
    segment_cloud: Callable | None = None          # () -> (SegmentCloud, segment ids) | None
    textures: object | None = None                 # the project's texture.blobs.TextureBank
    progress: Callable | None = None               # (stage, fraction) for long edits (texturing)


Operation = Callable[[Change, dict, EditContext], set]
OPERATIONS: dict[str, Operation] = {}


def operation(function: Operation) -> Operation:
    OPERATIONS[function.__name__] = function
    return function


# -- argument checks ---------------------------------------------------------------------------
def _arg(args: dict, name: str):
    if name not in args:
        raise EditError("is required", name)
    return args[name]


def _int(args: dict, name: str, default: int | None = None) -> int:
    value = args.get(name, default) if default is not None else _arg(args, name)
    if isinstance(value, bool) or not isinstance(value, int):
        raise EditError(f"must be an integer, got {value!r}", name)
    return value


def _vector(args: dict, name: str, size: int) -> np.ndarray:
    value = _arg(args, name)
    try:
        vector = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise EditError(f"must be {size} numbers, got {value!r}", name) from None
    if vector.shape != (size,) or not np.all(np.isfinite(vector)):
        raise EditError(f"must be {size} finite numbers, got {value!r}", name)
    return vector


def _points(args: dict, name: str) -> np.ndarray:
    value = _arg(args, name)
    try:
        points = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise EditError("must be a list of [u, v] points", name) from None
    if points.ndim != 2 or points.shape[1] != 2 or not np.all(np.isfinite(points)):
        raise EditError("must be a list of [u, v] points with finite coordinates", name)
    if len(points) < 3:
        raise EditError(f"needs at least 3 points, got {len(points)}", name)
    return points


def _polygon(model: Model, args: dict, name: str = "polygon") -> int:
    pid = _int(args, name)
    if pid not in model.polygons:
        raise EditError(f"no polygon with id {pid}", name, status=404)
    return pid


def _plane(model: Model, args: dict, name: str = "plane") -> int:
    pid = _int(args, name)
    if pid not in model.planes:
        raise EditError(f"no plane with id {pid}", name, status=404)
    return pid


def _ring(model: Model, pid: int, args: dict) -> int:
    ring = _int(args, "ring", 0)
    if not 0 <= ring <= len(model.polygons[pid]["holes"]):
        raise EditError(f"polygon {pid} has no ring {ring} (0 is the outline, 1.. the holes)", "ring")
    return ring


def _index(count: int, args: dict, name: str) -> int:
    k = _int(args, name)
    if not 0 <= k < count:
        raise EditError(f"{k} is out of range: the ring has {count}", name)
    return k


def _rings(record: dict) -> list[list]:
    return [list(record["outer"]), *[list(h) for h in record["holes"]]]


def _with_rings(record: dict, rings: list) -> dict:
    return {**record, "outer": [list(map(float, p)) for p in rings[0]],
            "holes": [[list(map(float, p)) for p in h] for h in rings[1:]]}


def _region(shape: shapely.Geometry, source: str, scale: float) -> shapely.Polygon:
    """A valid, non-degenerate polygon or an EditError saying why not."""
    if not isinstance(shape, shapely.Polygon) or shape.is_empty:
        raise EditError("would not leave one connected polygon", source)
    if shape.area <= (scale * 1e-3) ** 2:
        raise EditError("would make a polygon without area (its corners in a line or on one spot)", source)
    if not shape.is_valid:
        raise EditError(f"would make a self-intersecting polygon ({shapely.is_valid_reason(shape)})", source)
    return shape


def _rings_of(shape: shapely.Polygon) -> list[list]:
    shape = orient(shape, 1.0)
    return [np.asarray(shape.exterior.coords)[:-1].tolist()] + [np.asarray(h.coords)[:-1].tolist()
                                                                 for h in shape.interiors]


def new_polygon(change: Change, plane: int, rings: list, *, segment: int = -1, label: str = "",
                parent: int | None = None, side_of: int | None = None,
                information: np.ndarray | None = None) -> int:
    """A new polygon record; ``information`` (3, 3) for one placed from photos (see Model)."""
    pid = change.new_id("polygon")
    record = {"id": pid, "plane": plane, "parent": parent, "label": label, "segment": segment, "side_of": side_of}
    if information is not None:
        record["information"] = np.asarray(information, dtype=np.float64).tolist()
    change.put("polygon", pid, _with_rings(record, rings))
    return pid


def new_plane(change: Change, normal: np.ndarray, offset: float, segment: int = -1) -> int:
    pid = change.new_id("plane")
    normal = np.asarray(normal, dtype=np.float64)
    length = np.linalg.norm(normal)
    change.put("plane", pid, {"id": pid, "normal": (normal / length).tolist(), "offset": float(offset / length),
                              "segment": segment})
    return pid


def remove_polygon(change: Change, pid: int, with_children: bool = False) -> None:
    """The polygon, its side faces (with their textures), and its children's link to it, or with
    ``with_children`` the children too (with theirs)."""
    model = change.model
    for other, record in list(model.polygons.items()):
        if other not in model.polygons:
            continue   # a child's side face, already gone with it
        if record["side_of"] == pid or (with_children and record["parent"] == pid):
            remove_polygon(change, other, with_children)
        elif record["parent"] == pid:
            change.put("polygon", other, {**record, "parent": None})
    change.put("polygon", pid, None)
    _drop_texture(change, pid)


def _drop_texture(change: Change, pid: int) -> None:
    if pid in change.model.textures:
        change.put("texture", pid, None)


# -- operations --------------------------------------------------------------------------------
@operation
def select(change: Change, args: dict, context: EditContext) -> set:
    """Make a plane, a polygon or a segment the active one ({"kind", "id"}; no id clears)."""
    kind = _arg(args, "kind")
    if kind not in ("plane", "polygon", "segment"):
        raise EditError(f"must be plane, polygon or segment, got {kind!r}", "kind")
    if args.get("id") is None:
        change.put("state", "selection", None)
        return set()
    key = _int(args, "id")
    if key not in change.model.records[kind]:
        raise EditError(f"no {kind} with id {key}", "id", status=404)
    change.put("state", "selection", {"kind": kind, "id": key})
    return set()


def _edit_ring(change: Change, args: dict, edit: Callable[[list], None]) -> set:
    """Apply ``edit`` to the corner list of ring ``ring`` (0: the outline, default) of ``polygon``.

    ``edit`` replaces or inserts corners in the list it gets (a copy); it never changes a corner
    in place, since the old record shares them.
    """
    model = change.model
    pid = _polygon(model, args)
    ring = _ring(model, pid, args)
    rings = _rings(model.polygons[pid])
    edit(rings[ring])
    change.put("polygon", pid, _with_rings(model.polygons[pid], rings))
    return {pid}


@operation
def move_vertex(change: Change, args: dict, context: EditContext) -> set:
    """Drag vertex ``vertex`` of ring ``ring`` (0: outline) to ``to`` = [u, v] on the polygon's plane."""
    def edit(corners: list) -> None:
        corners[_index(len(corners), args, "vertex")] = _vector(args, "to", 2).tolist()
    return _edit_ring(change, args, edit)


@operation
def move_edge(change: Change, args: dict, context: EditContext) -> set:
    """Drag edge ``edge`` (from vertex ``edge`` to the next) of ring ``ring`` by ``by`` = [du, dv]."""
    def edit(corners: list) -> None:
        k = _index(len(corners), args, "edge")
        by = _vector(args, "by", 2)
        for j in (k, (k + 1) % len(corners)):
            corners[j] = (np.asarray(corners[j]) + by).tolist()
    return _edit_ring(change, args, edit)


@operation
def move_polygon(change: Change, args: dict, context: EditContext) -> set:
    """Drag the whole polygon by ``by`` = [du, dv] on its plane."""
    model = change.model
    pid = _polygon(model, args)
    by = _vector(args, "by", 2)
    rings = [(np.asarray(r) + by).tolist() for r in _rings(model.polygons[pid])]
    change.put("polygon", pid, _with_rings(model.polygons[pid], rings))
    return {pid}


@operation
def add_vertex(change: Change, args: dict, context: EditContext) -> set:
    """Insert a vertex into edge ``edge`` of ring ``ring``, at ``at`` = [u, v] (default its middle)."""
    def edit(corners: list) -> None:
        k = _index(len(corners), args, "edge")
        a, b = np.asarray(corners[k]), np.asarray(corners[(k + 1) % len(corners)])
        corners.insert(k + 1, (_vector(args, "at", 2) if "at" in args else (a + b) / 2).tolist())
    return _edit_ring(change, args, edit)


@operation
def remove_vertex(change: Change, args: dict, context: EditContext) -> set:
    """Remove vertex ``vertex`` of ring ``ring``; a ring keeps at least three."""
    def edit(corners: list) -> None:
        k = _index(len(corners), args, "vertex")
        if len(corners) <= 3:
            raise EditError("a ring keeps at least 3 vertices; remove the polygon instead", "vertex")
        del corners[k]
    return _edit_ring(change, args, edit)


@operation
def delete_polygon(change: Change, args: dict, context: EditContext) -> set:
    """Delete a polygon with the side faces extruded from it and its children: a window without
    the hole it sat in is no part of the building (undo brings them back)."""
    remove_polygon(change, _polygon(change.model, args), with_children=True)
    return set()


@operation
def merge(change: Change, args: dict, context: EditContext) -> set:
    """Replace coplanar ``polygons`` (ids) by the convex hull of them all, on the first one's plane."""
    model = change.model
    ids = _arg(args, "polygons")
    if not isinstance(ids, list) or len(ids) < 2:
        raise EditError("must list at least two polygon ids", "polygons")
    ids = [_polygon(model, {"polygons": i}, "polygons") for i in ids]
    if len(set(ids)) != len(ids):
        raise EditError("lists a polygon twice", "polygons")
    first = model.polygons[ids[0]]
    plane = model.plane(first["plane"])
    corners = []
    for pid in ids:
        other = model.plane(model.polygons[pid]["plane"])
        if not coplanar(plane, other, context.scale):
            raise EditError(f"polygon {pid} is not coplanar with polygon {ids[0]}", "polygons")
        corners.append(plane.to_2d(model.rings_3d(pid)[0]))
    hull = _region(shapely.MultiPoint(np.concatenate(corners)).convex_hull, "polygons", context.scale)
    for pid in ids[1:]:
        remove_polygon(change, pid)
    change.put("polygon", ids[0], _with_rings(first, _rings_of(hull)))
    return {ids[0]}


def coplanar(a: Plane, b: Plane, scale: float) -> bool:
    """Same plane within 5 degrees and a quarter of r_max at the first plane's origin."""
    sine = np.linalg.norm(np.cross(a.normal, b.normal))
    return bool(sine < COPLANAR_SINE and a.normal @ b.normal > 0 and abs(b.distance(a.origin[None])[0]) < scale / 4)


@operation
def sketch_polygon(change: Change, args: dict, context: EditContext) -> set:
    """A new polygon on ``plane`` from approximate corners ``points`` ([[u, v], ...]); polygons it
    overlaps on that plane are removed."""
    model = change.model
    plane_id = _plane(model, args)
    shape = _region(shapely.Polygon(_points(args, "points")), "points", context.scale)
    plane = model.plane(plane_id)
    for pid, record in list(model.polygons.items()):
        other = model.plane(record["plane"])
        if record["plane"] != plane_id and not coplanar(plane, other, context.scale):
            continue
        there = shapely.Polygon(plane.to_2d(model.rings_3d(pid)[0]))
        if there.is_valid and there.intersection(shape).area > 0.01 * min(there.area, shape.area):
            remove_polygon(change, pid)
    segment = model.planes[plane_id]["segment"]
    label = args.get("label", "")
    _check_label(label)
    return {new_polygon(change, plane_id, _rings_of(shape), segment=segment, label=label)}


@operation
def sketch_on_shot(change: Change, args: dict, context: EditContext) -> set:
    """A new polygon from corners ``points`` ([[x, y], ...], undistorted pixels) sketched on photo
    ``shot``, each corner's ray met with a plane: ``plane`` a plane id, or "best" (the plane of the
    best-scoring segment); without ``plane``, the same polygon in further ``views`` ([{"shot",
    "points"}], corners in the same order) triangulated by DLT (a segment's plane within 10 degrees
    adopted). Optional ``label``. The polygon keeps how well the photos fix it (its record's
    ``information``), so that the snap moves it no further than that allows (snap.bounds)."""
    from snapwright.photo.accuracy import placement_information, sketch_sigma
    from snapwright.photo.single_shot import lift_to_plane
    from snapwright.photo.sketch import check_sketch
    from snapwright.photo.triangulate import triangulate_polygon

    photos = context.photos
    if photos is None:
        raise EditError("the project has no photo network", "shot")
    shot = _shot(photos, args, "shot")
    pixels = _sketch(args, "points", check_sketch)
    label = args.get("label", "")
    _check_label(label)
    model = change.model
    choice = args.get("plane")
    segment, plane_id = -1, None
    if choice is None:
        views = args.get("views")
        if not isinstance(views, list) or not views:
            raise EditError('give a plane id, "best", or the polygon in further shots as views', "plane")
        shots, sketches = [shot], [pixels]
        for k, view in enumerate(views):
            if not isinstance(view, dict):
                raise EditError("must each be {\"shot\", \"points\"}", f"views[{k}]")
            shots.append(_shot(photos, view, "shot"))
            sketches.append(_sketch(view, "points", check_sketch))
            if len(sketches[-1]) != len(pixels):
                raise EditError(f"has {len(sketches[-1])} corners, the sketch {len(pixels)}", f"views[{k}]")
        best = _best_segment(photos, shot, pixels, context, required=False)
        candidate = None if best is None else np.array([*model.segments[best]["normal"], model.segments[best]["offset"]])
        try:
            found = triangulate_polygon(shots, sketches, candidate)
        except SnapwrightError as error:
            raise EditError(error.reason, "views") from None
        row, corners = found.plane, found.corners
        segment = best if found.adjusted else -1
        # the pixel noise from the spare observations of the corners (3 unknowns each, 2 on a plane)
        sigma = (sketch_sigma(found.residuals, 2) if found.adjusted else
                 sketch_sigma(found.triangulated_residuals, 3))
        information = placement_information(lambda views: triangulate_polygon(shots, views, candidate).corners,
                                            sketches, sigma)
    else:
        if choice == "best":
            segment = _best_segment(photos, shot, pixels, context, required=True)
            record = model.segments[segment]
            row = np.array([*record["normal"], record["offset"]])
            # the segment's own plane in the model when it is still where the segment is
            fitted = Plane(row[:3], float(row[3]))
            plane_id = next((p for p, r in sorted(model.planes.items())
                             if r["segment"] == segment and coplanar(model.plane(p), fitted, context.scale)), None)
        else:
            plane_id = _plane(model, args)
            plane = model.plane(plane_id)
            row, segment = np.array([*plane.normal, plane.offset]), model.planes[plane_id]["segment"]
        try:
            corners = lift_to_plane(shot, pixels, row)
        except SnapwrightError as error:
            raise EditError(error.reason, "plane") from None
        information = placement_information(lambda views: lift_to_plane(shot, views[0], row), [pixels])
    if plane_id is None:
        plane_id = new_plane(change, row[:3], float(row[3]), segment)
    flat = change.model.plane(plane_id).to_2d(corners)
    shape = _region(shapely.Polygon(flat), "points", context.scale)
    return {new_polygon(change, plane_id, _rings_of(shape), segment=segment, label=label, information=information)}


def _shot(photos, args: dict, name: str):
    sid = _int(args, name)
    if sid not in photos.shots:
        raise EditError(f"no shot with id {sid}", name, status=404)
    return photos.shots[sid]


def _sketch(args: dict, name: str, check) -> np.ndarray:
    value = _arg(args, name)
    try:
        return check(np.asarray(value, dtype=np.float64), name)
    except (TypeError, ValueError):
        raise EditError("must be a list of [x, y] pixels", name) from None
    except SnapwrightError as error:
        raise EditError(error.reason, name) from None


def _best_segment(photos, shot, pixels: np.ndarray, context: EditContext, required: bool) -> int | None:
    """The model's id of the best accepted segment for the sketch, or None (an EditError when required)."""
    cloud = context.segment_cloud() if context.segment_cloud else None
    if cloud is None:
        if required:
            raise EditError("the project has no segmented cloud to choose a plane from", "plane")
        return None
    ranked, verdict, _ = photos.candidates(shot.id, pixels, cloud)
    if not ranked and required:
        raise EditError(f"no plane found: {verdict.reason}", "plane")
    return ranked[0]["segment"] if ranked else None


@operation
def sketch_plane(change: Change, args: dict, context: EditContext) -> set:
    """A new plane hinged on edge ``edge`` (ring ``ring``) of ``polygon`` through the 3D ``point``,
    with a rectangle from the edge to the point's distance as its polygon."""
    model = change.model
    pid = _polygon(model, args)
    ring = _ring(model, pid, args)
    corners = model.rings_3d(pid)[ring]
    k = _index(len(corners), args, "edge")
    a, b = corners[k], corners[(k + 1) % len(corners)]
    point = _vector(args, "point", 3)
    along = (b - a) / np.linalg.norm(b - a)
    across = (point - a) - ((point - a) @ along) * along
    height = np.linalg.norm(across)
    if height <= context.scale * 1e-3:
        raise EditError("lies on the edge's line: it picks no plane", "point")
    across /= height
    # the edge is walked b -> a, against its own polygon, so the two faces are oriented alike
    rectangle = np.array([b, a, a + height * across, b + height * across])
    normal = newell_normal(rectangle)
    plane_id = new_plane(change, normal, float(normal @ a))
    return {new_polygon(change, plane_id, [change.model.plane(plane_id).to_2d(rectangle).tolist()])}


@operation
def connect(change: Change, args: dict, context: EditContext) -> set:
    """Make ``child`` a child of ``parent``: side faces from the child's edges to the parent's plane,
    and the child's outline cut out of the parent (P_parent minus P_child)."""
    model = change.model
    child, parent = _polygon(model, args, "child"), _polygon(model, args, "parent")
    if child == parent:
        raise EditError("a polygon cannot be its own parent", "parent")
    ancestor = model.polygons[parent]["parent"]
    while ancestor is not None:
        if ancestor == child:
            raise EditError(f"polygon {parent} is already below polygon {child} in the hierarchy", "parent")
        ancestor = model.polygons[ancestor]["parent"]
    parent_record = model.polygons[parent]
    parent_plane = model.plane(parent_record["plane"])
    outline = model.rings_3d(child)[0]
    if abs(parent_plane.normal @ newell_normal(outline)) < np.cos(np.radians(60)):
        raise EditError("is not facing its parent's plane: extruding it would not make side faces", "child")
    footprint = parent_plane.to_2d(outline)
    cut = shapely.Polygon(parent_record["outer"], parent_record["holes"]).difference(shapely.Polygon(footprint))
    if cut.is_empty:
        raise EditError(f"covers all of polygon {parent}", "child")
    if not shapely.Polygon(parent_record["outer"]).intersects(shapely.Polygon(footprint)):
        raise EditError(f"does not lie over polygon {parent}", "child")
    for side in [i for i, r in model.polygons.items() if r["side_of"] == child]:
        change.put("polygon", side, None)   # connecting again replaces the old side faces
    changed = {child, parent}
    pieces = sorted(getattr(cut, "geoms", [cut]), key=lambda g: -g.area)
    change.put("polygon", parent, _with_rings(parent_record, _rings_of(_region(pieces[0], "child", context.scale))))
    for piece in pieces[1:]:
        if piece.area > (context.scale * 1e-3) ** 2:
            changed.add(new_polygon(change, parent_record["plane"], _rings_of(piece), segment=parent_record["segment"],
                                    label=parent_record["label"], parent=parent_record["parent"]))
    change.put("polygon", child, {**model.polygons[child], "parent": parent})
    dropped = parent_plane.to_3d(footprint)
    label = parent_record["label"]
    for j in range(len(outline)):
        a, b = outline[j], outline[(j + 1) % len(outline)]
        a2, b2 = dropped[j], dropped[(j + 1) % len(outline)]
        quad = np.array([b, a, a2, b2])
        normal = newell_normal(quad)
        if np.linalg.norm(np.cross(quad[1] - quad[0], quad[2] - quad[1])) <= (context.scale * 1e-3) ** 2:
            continue   # the child touches the parent plane along this edge: no side face
        plane_id = new_plane(change, normal, float(normal @ quad.mean(axis=0)))
        plane = change.model.plane(plane_id)
        changed.add(new_polygon(change, plane_id, [plane.to_2d(quad).tolist()], label=label, parent=child,
                                side_of=child))
    return changed


@operation
def split_segment(change: Change, args: dict, context: EditContext) -> set:
    """Split a segment in two by k-means (k = 2) on its points' distances to its plane (parallel
    structures such as windows behind a facade) and polygonize both halves afresh."""
    model = change.model
    key = _int(args, "segment")
    if key not in model.segments:
        raise EditError(f"no segment with id {key}", "segment", status=404)
    if context.points is None or context.labels is None or context.polygonize is None:
        raise EditError("the project has no point cloud to split", "segment")
    members = np.flatnonzero(context.labels == key)
    if len(members) < 6:
        raise EditError(f"has {len(members)} points: too few to split", "segment")
    record = model.segments[key]
    offsets = context.points[members] @ np.asarray(record["normal"]) - record["offset"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # an empty cluster is reported below, in words
        _, cluster = kmeans2(offsets.reshape(-1, 1), np.array([[offsets.min()], [offsets.max()]]),
                             minit="matrix", iter=50)
    if np.bincount(cluster, minlength=2).min() < 3:
        raise EditError("its points do not fall into two groups", "segment")
    for pid, polygon in list(model.polygons.items()):
        if polygon["segment"] == key:
            remove_polygon(change, pid)
    new_key = change.new_id("segment")
    labels = context.labels.copy()
    labels[members[cluster == 1]] = new_key
    planes = {}
    for part, segment in ((0, key), (1, new_key)):
        chosen = members[cluster == part]
        normal, offset = context.fit_plane(context.points[chosen])
        if np.dot(normal, record["normal"]) < 0:
            normal, offset = -normal, -offset
        change.put("segment", segment, {"id": segment, "normal": [float(x) for x in normal], "offset": float(offset),
                                        "points": int(len(chosen))})
        planes[segment] = new_plane(change, normal, offset, segment)
    changed: set = set()
    # both halves' planes first: each half's outline may run along the other's (recon.neighbour_corners)
    for segment, plane_id in planes.items():
        for made in context.polygonize(change.model.plane(plane_id), context.points[labels == segment], segment,
                                       labels, model.segments):
            rings = [made.exterior.tolist()] + [h.tolist() for h in made.holes]
            changed.add(new_polygon(change, plane_id, rings, segment=segment))
    change.relabel(members[cluster == 1], key, new_key)
    return changed


@operation
def transform_component(change: Change, args: dict, context: EditContext) -> set:
    """Apply the affine ``matrix`` (4 x 4 or 3 x 4, row-major) to every polygon connected to
    ``polygon`` through matches, then snap again."""
    model = change.model
    pid = _polygon(model, args)
    try:
        matrix = np.asarray(_arg(args, "matrix"), dtype=np.float64)
    except (TypeError, ValueError):
        raise EditError("must be a 4 x 4 or 3 x 4 matrix of numbers", "matrix") from None
    if matrix.shape not in ((4, 4), (3, 4)) or not np.all(np.isfinite(matrix)):
        raise EditError("must be a 4 x 4 or 3 x 4 matrix of finite numbers", "matrix")
    if matrix.shape == (4, 4) and not np.allclose(matrix[3], [0, 0, 0, 1]):
        raise EditError("must be affine: its last row is 0 0 0 1", "matrix")
    linear, shift = matrix[:3, :3], matrix[:3, 3]
    if abs(np.linalg.det(linear)) < 1e-9:
        raise EditError("is singular: it would flatten the model", "matrix")
    component = connected_component(model, pid)
    mirror = np.linalg.det(linear) < 0
    for member in sorted(component):
        rings = [r @ linear.T + shift for r in model.rings_3d(member)]
        if mirror:
            rings = [r[::-1] for r in rings]   # a mirror turns the rings: keep them counter-clockwise outside
        normal = newell_normal(rings[0])
        place_polygon(change, member, normal, float(normal @ rings[0].mean(axis=0)), rings)
    return component


def place_polygon(change: Change, pid: int, normal: np.ndarray, offset: float, rings: list[np.ndarray]) -> None:
    """Put a polygon's (k, 3) rings on the plane (normal, offset): its plane moves with it, or, when
    other polygons share that plane, it gets a plane of its own."""
    model = change.model
    record = model.polygons[pid]
    plane_id = record["plane"]
    if len(model.polygons_on(plane_id)) > 1:
        plane_id = new_plane(change, normal, offset, model.planes[plane_id]["segment"])
    else:
        length = np.linalg.norm(normal)
        change.put("plane", plane_id, {**model.planes[plane_id], "normal": (np.asarray(normal) / length).tolist(),
                                       "offset": float(offset / length)})
    plane = change.model.plane(plane_id)
    change.put("polygon", pid, _with_rings({**record, "plane": plane_id}, [plane.to_2d(r).tolist() for r in rings]))


def connected_component(model: Model, pid: int) -> set:
    """The polygon ids reachable from ``pid`` through the model's matches."""
    stored = model.state["adjacency"] or {"vv": [], "ve": [], "vf": []}
    neighbours: dict[int, set] = {}
    for a, b in [(r[0], r[3]) for r in stored["vv"] + stored["ve"]] + [(r[0], r[3]) for r in stored["vf"]]:
        neighbours.setdefault(a, set()).add(b)
        neighbours.setdefault(b, set()).add(a)
    seen, todo = {pid}, [pid]
    while todo:
        for other in neighbours.get(todo.pop(), ()):
            if other not in seen and other in model.polygons:
                seen.add(other)
                todo.append(other)
    return seen


@operation
def flip_polygon(change: Change, args: dict, context: EditContext) -> set:
    """Move a polygon onto another plane (its corners projected onto it)."""
    model = change.model
    pid = _polygon(model, args)
    plane_id = _plane(model, args)
    target = model.plane(plane_id)
    rings3d = model.rings_3d(pid)
    if abs(newell_normal(rings3d[0]) @ target.normal) < 0.1:
        raise EditError("is nearly perpendicular to the polygon: it would collapse onto a line", "plane")
    shape = shapely.Polygon(target.to_2d(rings3d[0]), [target.to_2d(r) for r in rings3d[1:]])
    shape = _region(shape, "plane", context.scale)
    record = model.polygons[pid]
    change.put("polygon", pid, _with_rings({**record, "plane": plane_id,
                                            "segment": model.planes[plane_id]["segment"]}, _rings_of(shape)))
    return {pid}


@operation
def set_label(change: Change, args: dict, context: EditContext) -> set:
    """Give a polygon a semantic label (one of LABELS, or "" for none)."""
    model = change.model
    pid = _polygon(model, args)
    label = _arg(args, "label")
    _check_label(label)
    change.put("polygon", pid, {**model.polygons[pid], "label": label})
    return set()


def _check_label(label) -> None:
    if label != "" and label not in LABELS:
        raise EditError(f"must be one of {', '.join(LABELS)} or empty, got {label!r}", "label")


def check_polygons(change: Change, scale: float) -> None:
    """Every polygon the edit touched is still a valid region on an existing plane."""
    model = change.model
    for pid in change.changed("polygon"):
        record = model.polygons.get(pid)
        if record is None:
            continue
        if record["plane"] not in model.planes:
            raise EditError(f"polygon {pid} would be left without its plane {record['plane']}", "polygon")
        if any(len(r) < 3 for r in _rings(record)):
            raise EditError(f"polygon {pid} would have a ring with fewer than 3 vertices", "polygon")
        _region(shapely.Polygon(record["outer"], record["holes"]), f"polygon {pid}", scale)


# -- textures (thesis 6.6.2) -------------------------------------------------------------------
TEXTURE_MEMORY = 3 * 1024 ** 3      # bytes texturing may hold at once (see texture.texturing)


def _photos_for_textures(context: EditContext, source: str):
    if context.photos is None:
        raise EditError("the project has no photo network to take textures from", source)
    if context.textures is None:
        raise EditError("the project cannot store textures", source)
    return context.photos


def _texture_setup(model: Model, photos) -> tuple[list, dict]:
    """The model's polygons as occluders and the network's shots as views."""
    from snapwright.texture.texturing import View
    from snapwright.texture.visibility import Occluders

    occluders = Occluders([(pid, model.rings_3d(pid)) for pid in sorted(model.polygons)])
    originals = photos.cache.network.shots
    views = {sid: View.of(shot, originals[sid]) for sid, shot in photos.shots.items()}
    return occluders, views


def _surface(model: Model, pid: int):
    from snapwright.texture.texturing import Surface

    plane = model.plane(model.polygons[pid]["plane"])
    return Surface(pid, model.rings_3d(pid), (plane.normal, float(plane.offset)))


def _store_texture(change: Change, context: EditContext, pid: int, result, shadows: bool, **extra) -> None:
    used = sorted(int(s) for s in np.unique(result.mask[result.mask >= 0]))
    blob = context.textures.put(pid, result.image, result.mask,
                                {"seen": result.sources, "stats": result.stats, "shadows": shadows})
    change.put("texture", pid, {"polygon": pid, "version": blob, **result.grid.fields(), "sources": used,
                                "shadows": shadows, **extra})


@operation
def texture_polygons(change: Change, args: dict, context: EditContext) -> set:
    """Texture ``polygons`` (ids; omitted: all) from the photos at ``texels_per_metre`` (default
    200): per texel the best shot that sees it, Poisson-blended; ``shadows`` (default: where the
    photos' sun directions are known) compensates the model's cast shadows. A polygon no photo
    sees gets no texture (and loses an old one)."""
    from snapwright.texture.grid import TexelGrid, check_texels_per_metre
    from snapwright.texture.sun import sun_directions
    from snapwright.texture.texturing import estimated_bytes, texture_surfaces

    photos = _photos_for_textures(context, "polygons")
    model = change.model
    given = args.get("polygons")
    if given is None:
        ids = sorted(model.polygons)
    elif not isinstance(given, list) or not given:
        raise EditError("must list polygon ids (or be left out for all)", "polygons")
    else:
        ids = sorted({_polygon(model, {"polygons": i}, "polygons") for i in given})
    if not ids:
        raise EditError("the model has no polygons to texture", "polygons")
    try:
        t = check_texels_per_metre(args.get("texels_per_metre", 200))
    except SnapwrightError as error:
        raise EditError(error.reason, "texels_per_metre") from None
    suns = sun_directions(photos.cache.network)
    shadows = args.get("shadows", bool(suns))
    if not isinstance(shadows, bool):
        raise EditError(f"must be true or false, got {shadows!r}", "shadows")
    if shadows and not suns:
        raise EditError("needs the photos' sun directions, and the network gives none", "shadows")
    surfaces = [_surface(model, pid) for pid in ids]
    grids = [TexelGrid.of_polygon(s.rings, model.plane(model.polygons[s.polygon]["plane"]), t) for s in surfaces]
    needed = estimated_bytes(grids)
    if needed > TEXTURE_MEMORY:
        raise EditError(f"{t:g} texels per metre needs about {needed / 1024 ** 3:.1f} GB for these "
                        f"{sum(g.size for g in grids):,} texels (at most {TEXTURE_MEMORY / 1024 ** 3:.0f} GB); "
                        "choose fewer texels per metre or fewer polygons", "texels_per_metre")
    occluders, views = _texture_setup(model, photos)
    results = texture_surfaces(surfaces, occluders, views, t, suns=suns if shadows else None,
                               progress=context.progress)
    for pid in ids:
        if pid in results:
            _store_texture(change, context, pid, results[pid], shadows)
        elif pid in model.textures:
            change.put("texture", pid, None)      # no photo sees it now: an old texture would be stale
    return set()


@operation
def brush_texture(change: Change, args: dict, context: EditContext) -> set:
    """Repaint the texture of ``polygon`` under a stroke from ``shot``: ``points`` [[x, y, z], ...]
    (world, on or near the polygon's plane), ``radius`` in metres; texels the shot cannot see keep
    their source (counted in the record's ``unreached``). The texture is blended again."""
    from snapwright.texture.blobs import decode_mask
    from snapwright.texture.brush import repaint, stroke_texels
    from snapwright.texture.grid import TexelGrid
    from snapwright.texture.sun import sun_directions
    from snapwright.texture.texturing import texture_surfaces
    from snapwright.texture.visibility import seen_by

    photos = _photos_for_textures(context, "polygon")
    model = change.model
    pid = _polygon(model, args)
    record = model.textures.get(pid)
    if record is None:
        raise EditError(f"polygon {pid} has no texture yet: texture it first", "polygon", status=409)
    shot = _shot(photos, args, "shot")
    value = _arg(args, "points")
    try:
        points = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise EditError("must be a list of [x, y, z] points", "points") from None
    if points.ndim != 2 or points.shape[1] != 3 or not len(points) or not np.all(np.isfinite(points)):
        raise EditError("must be a non-empty list of [x, y, z] points with finite coordinates", "points")
    radius = args.get("radius")
    if isinstance(radius, bool) or not isinstance(radius, (int, float)) or not np.isfinite(radius) or radius <= 0:
        raise EditError(f"must be a positive number of metres, got {radius!r}", "radius")
    surface = _surface(model, pid)
    grid = TexelGrid.of_record(record)
    normal, offset = surface.plane
    if abs(float(normal @ grid.origin) - offset) > 0.5 / grid.texels_per_metre or abs(normal @ grid.u) > 1e-6 \
            or abs(normal @ grid.v) > 1e-6:
        raise EditError(f"polygon {pid} has moved since it was textured: texture it again", "polygon", status=409)
    try:
        stroke = stroke_texels(grid, surface.plane, points, float(radius)) & grid.inside(surface.rings)
    except SnapwrightError as error:
        raise EditError(error.reason, "points") from None
    if not stroke.any():
        raise EditError(f"misses polygon {pid}", "points")
    occluders, views = _texture_setup(model, photos)
    seen = seen_by(grid, surface.plane, shot, occluders, pid, views[shot.id].margin)
    if seen is None or not (seen & stroke).any():
        raise EditError(f"shot {shot.id} sees none of the stroke on polygon {pid}", "shot")
    mask = decode_mask(context.textures.raw(record["version"])[2])
    mask, _, unreached = repaint(mask, stroke, seen, shot.id)
    suns = sun_directions(photos.cache.network) if record.get("shadows") else None
    results = texture_surfaces([surface], occluders, views, grid.texels_per_metre, suns=suns,
                               masks={pid: (grid, mask)}, progress=context.progress)
    _store_texture(change, context, pid, results[pid], bool(record.get("shadows")), unreached=unreached)
    return set()
