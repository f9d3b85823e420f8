"""Protrusions (balcony slabs and parapets, ledges) modeled as boxes in front of a closed model's walls.

A plate thinner than the RANSAC band (a 0.2 m slab, a 0.12 m parapet, both under 2 sigma of a
0.13 m noise) is one segment holding both its faces: along the normal its points are one unimodal
mixture, and phase 1 gives one polygon with no thickness, which cannot be part of a closed model
(the soup then stays open), on a plane tilted by the two faces' different extents. Where the
points carry oriented normals (a scanner's, or the synthetic scan's), the two faces part by which
way their points face: each face's offset is the mean of its own points, with a standard error of
sigma / sqrt(n), a few millimetres for a few hundred points, so the thickness is resolved although
the faces are not apart in position.

1. :func:`snapwright.recon.plates.thin_plates`: the segments whose points face both ways, the outer
   side's offset (the points facing the plane's way) beyond the inner one's by more than the
   Bonferroni bound in standard errors (unoriented normals on one surface give two groups at the same offset).
2. Those polygons are left out of the snapping, so the building closes without them
   (``recon.pipeline``); :func:`model_protrusions` then makes each (its points:
   :func:`plate_pieces`) a box in the frame of the nearest wall whose axes it is within 10
   degrees of (the snapping's orthogonality prior, here exact): its two faces at their points'
   mean offsets, its sides where each face's points end (:func:`_spread`: a first guess from the
   variance of an even spread blurred by the noise, w^2 / 12 + sigma^2, then each end by maximum
   likelihood of the blurred step; the outline through the outermost points would stand a noise
   deviation out, and that of the merged segment halfway between the faces' ends). The thesis's
   hierarchy extrudes a child's outline to its parent (5.6.5); here the depth is the plate's own
   measured thickness. Plates too small for a segment are looked for among the unclaimed points
   round the boxes (:func:`_spare_plates`).
3. Faces of boxes and walls facing one way within ``reach`` of each other are made one plane
   (a wall's where one is among them, else the precision-weighted mean), so a slab's back
   reaches its wall exactly and a parapet's ends run flush with the slab's.
4. Boxes that touch form one protrusion; one standing on exactly one wall becomes the outer
   surface of their union (``synth.surface.union_pieces``, the truth's own construction) less
   its faces on the wall, and its footprint is cut into the wall as a hole on shared vertices
   (``recon.recesses.with_holes``), so the model stays closed by index. Anything else is skipped
   and counted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from scipy.optimize import linprog
from scipy.special import ndtr
from scipy.stats import norm

from snapwright.geometry import closed_by_index, connected_labels, newell_normal
from snapwright.io.mesh import PolygonMesh
from snapwright.model import PlanarPolygon, Plane
from snapwright.recon.planes import CELL_POINTS
from snapwright.recon.plates import PLATE_LEVEL, two_sided
from snapwright.recon.recesses import FACING, best_trial, mesh_walls, with_holes
from snapwright.snap.close import boundary_loops
from snapwright.synth.parts import ConvexPart, Halfspace
from snapwright.synth.surface import surface_mesh, union_pieces

PARALLEL = np.cos(np.radians(10.0))   # a plate this near a wall's axis is boxed in the wall's frame
ON_PLANE = 1e-6             # metres: a box's face on its wall's plane (round-off of the welded model)
UP = np.array([0.0, 0.0, 1.0])


def plate_pieces(polygons: list[PlanarPolygon], plates: dict[int, np.ndarray], points: np.ndarray,
                 reach: float) -> list[tuple[Plane, np.ndarray]]:
    """Per phase-1 polygon of a plate segment, its plane and the segment's points over it (its
    outline grown by ``reach``): one segment may hold several plates in one plane (the side
    parapets of balconies above one another), and each is a box of its own."""
    pieces = []
    for polygon in polygons:
        if polygon.segment in plates:
            index = plates[polygon.segment]
            flat = polygon.plane.to_2d(points[index])
            pieces.append((polygon.plane, index[shapely.contains_xy(polygon.shape.buffer(reach), flat[:, 0], flat[:, 1])]))
    return pieces


@dataclass
class _Face:
    """A box's bounding plane (outward unit normal, offset), the precision of its offset (1 /
    variance; np.inf for a wall) and a point of it, where nearness to other faces is measured."""

    normal: np.ndarray
    offset: float
    precision: float
    block: int                 # -1: a wall (reversed: it bounds what stands in front of it)
    point: np.ndarray


@dataclass
class Protrusions:
    """The model with its protrusions added, and how many plates there were, protrusions modeled
    and plates skipped."""

    mesh: PolygonMesh
    plates: int = 0
    modeled: int = 0           # protrusions (touching boxes on one wall) cut into the model
    skipped: int = 0           # plates not modeled: off every wall's axes, on no or two walls, not cut cleanly

    def report(self) -> dict:
        return {"plates": self.plates, "modeled": self.modeled, "skipped": self.skipped}


def model_protrusions(mesh: PolygonMesh, plates: list[tuple[Plane, np.ndarray]], points: np.ndarray,
                      normals: np.ndarray, sigma: float, reach: float, spare: np.ndarray | None = None
                      ) -> Protrusions:
    """``mesh`` (closed, welded) with the thin ``plates`` (each its plane and its points' indices,
    :func:`snapwright.recon.plates.thin_plates`) added as boxes standing on its walls; ``sigma`` is
    the points' noise.

    ``spare`` (indices of points no segment claimed) may hold plates too small for a segment
    (a balcony's side parapets under phase 1's min_points): those within the boxes' reach and
    beyond ``reach`` of every wall's plane are searched as well (:func:`_spare_plates`)."""
    result = Protrusions(mesh, plates=len(plates))
    walls = _walls(mesh)
    faces: list[_Face] = [_Face(-plane.normal, -plane.offset, np.inf, -1, centre) for _, plane, centre in walls]
    blocks = 0
    for plane, index in plates:
        box = _box_faces(plane.normal, points[index], normals[index], walls, sigma, blocks)
        if box is None:
            result.skipped += 1
            continue
        faces += box
        blocks += 1
    if spare is not None and blocks:
        # clear of the walls: their openings' reveals face across them, as a parapet's faces do
        clear = np.all([np.abs(plane.distance(points)) > reach for _, plane, _ in walls], axis=0)
        for direction, index in _spare_plates(faces, _bounds(faces, blocks), points, normals, spare, clear, reach):
            box = _box_faces(direction, points[index], normals[index], walls, sigma, blocks)
            if box is not None:
                faces += box
                blocks += 1
                result.plates += 1
    _snap_planes(faces, reach, _bounds(faces, blocks))
    parts = {}
    for k in range(blocks):
        try:
            parts[k] = ConvexPart([Halfspace(f.normal, f.offset, "balcony") for f in faces if f.block == k],
                                  f"box {k}")
        except ValueError:       # snapping its faces made it flat
            result.skipped += 1
    on_wall = {k: {w for w, (_, plane, _) in enumerate(walls) if any(
        f.block == k and f.normal @ plane.normal < -PARALLEL and abs(f.offset + plane.offset) < ON_PLANE
        for f in faces)} for k in parts}
    vertices, faces_out, groups, objects = mesh.vertices, list(mesh.faces), list(mesh.groups), list(mesh.objects)
    for group in _touching(parts):
        touched = set().union(*(on_wall[k] for k in group))
        if len(touched) != 1:
            result.skipped += len(group)
            continue
        name, plane, _ = walls[touched.pop()]
        cut = _cut_in((vertices, faces_out, groups, objects), [parts[k] for k in group], name, plane,
                      f"protrusion_{result.modeled}")
        if cut is None:
            result.skipped += len(group)
            continue
        vertices, faces_out, groups, objects = cut
        result.modeled += 1
    if result.modeled:
        result.mesh = PolygonMesh(vertices, faces_out, groups, objects)
    return result


def _walls(mesh: PolygonMesh) -> list[tuple[str, Plane, np.ndarray]]:
    """The mesh's walls (``recon.recesses.mesh_walls``) with their centres."""
    return [(name, plane, plane.to_3d(plane.to_2d(corners.mean(axis=0)[None]))[0])
            for name, _, plane, corners in mesh_walls(mesh)]


def _box_faces(direction: np.ndarray, points: np.ndarray, normals: np.ndarray, walls: list, sigma: float,
               block: int) -> list[_Face] | None:
    """The six faces of a plate's box in the frame (normal, horizontal, up) of the nearest wall
    it is within 10 degrees of an axis of; None where there is none."""
    centre = points.mean(axis=0)
    frames = []
    for _, wall, _ in walls:
        horizontal = np.cross(UP, wall.normal)
        axes = [wall.normal, horizontal / np.linalg.norm(horizontal), UP]
        match = [k for k, axis in enumerate(axes) if abs(axis @ direction) > PARALLEL]
        if match:
            frames.append((abs(wall.distance(centre[None])[0]), axes, match[0]))
    if not frames:
        return None
    _, axes, k = min(frames, key=lambda f: f[0])
    across = axes[k] * np.sign(axes[k] @ direction)
    outward = normals @ across > 0
    sides = [points[outward], points[~outward]]
    faces = []
    # the two faces along the plate's normal: their points' mean offsets
    for sign, side in ((1.0, sides[0]), (-1.0, sides[1])):
        offset = float(np.mean(side @ across))
        faces.append(_Face(sign * across, sign * offset, len(side) / sigma ** 2, block, centre))
    # across the other two axes: the wider of the two faces' spreads
    for axis in (axes[j] for j in range(3) if j != k):
        ends = [_spread(side @ axis, sigma) for side in sides]
        low = min(ends, key=lambda e: e[0])
        high = max(ends, key=lambda e: e[1])
        faces.append(_Face(-axis, -low[0], low[2], block, centre))
        faces.append(_Face(axis, high[1], high[2], block, centre))
    if any(faces[j].offset + faces[j + 1].offset <= 0 for j in (0, 2, 4)):
        return None     # no thickness or width left: nothing to box
    for face in faces:   # each face's point on the face, for nearness
        face.point = centre + (face.offset - face.normal @ centre) * face.normal
    return faces


def _spare_plates(faces: list[_Face], bounds: np.ndarray, points: np.ndarray, normals: np.ndarray,
                  spare: np.ndarray, clear: np.ndarray, reach: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(direction, point indices) of the plates among the ``spare`` points inside the boxes'
    reach: per region of boxes whose bounds come within ``reach`` (one balcony's slab and
    parapet), the spare points inside it (grown by ``reach``: a face's noise reaches that far)
    facing along one of its first box's axes. Those ``clear`` (of the walls) are split where their
    offsets along the axis leave a gap over ``reach``; a run that is two-sided (:func:`snapwright.recon.plates.two_sided`,
    at the Bonferroni level over the candidates) is a plate, with every facing point in its range."""
    grown = np.stack([bounds[:, 0] - reach, bounds[:, 1] + reach], axis=1)
    pairs = [(a, b) for a in range(len(bounds)) for b in range(a + 1, len(bounds))
             if np.all(grown[a, 0] <= grown[b, 1]) and np.all(grown[b, 0] <= grown[a, 1])]
    label = connected_labels(len(bounds), np.array(pairs, dtype=np.int64))
    candidates = []
    for region in range(int(label.max()) + 1):
        members = np.flatnonzero(label == region)
        low, high = grown[members, 0].min(axis=0), grown[members, 1].max(axis=0)
        inside = spare[np.all((points[spare] >= low) & (points[spare] <= high), axis=1)]
        axes = [f.normal for f in faces if f.block == members[0]][::2]   # one of each opposite pair
        for axis in axes:
            along = inside[np.abs(normals[inside] @ axis) >= FACING]
            offsets = points[along] @ axis
            apart = np.sort(offsets[clear[along]])
            for run in np.split(apart, np.flatnonzero(np.diff(apart) > reach) + 1):
                if len(run):
                    within = (offsets >= run[0]) & (offsets <= run[-1])
                    candidates.append((axis, along[within], along[within & clear[along]]))
    if not candidates:
        return []
    bound = norm.isf(PLATE_LEVEL / len(candidates))
    return [(axis, index) for axis, index, test in candidates
            if len(test) >= CELL_POINTS and two_sided(points[test], normals[test], axis, bound)]


def _spread(values: np.ndarray, sigma: float) -> tuple[float, float, float]:
    """(low end, high end, precision of an end) of an even spread of ``values`` blurred by noise
    ``sigma``. A first guess from the variance (w^2 / 12 + sigma^2), then each end by maximum
    likelihood on the values within 4 sigma of it (:func:`_end`)."""
    mean, variance = float(values.mean()), float(values.var())
    width = float(np.sqrt(max(12 * (variance - sigma ** 2), 0.0)))
    low, low_count = _end(values, mean - width / 2, sigma, -1.0)
    high, high_count = _end(values, mean + width / 2, sigma, 1.0)
    # an end's standard error is about sigma over the root of the values near it
    return low, high, min(low_count, high_count) / (4 * sigma ** 2)


def _end(values: np.ndarray, guess: float, sigma: float, side: float) -> tuple[float, int]:
    """The end of an even spread near ``guess`` (``side`` +1: its high end) and how many values
    placed it: near the end the density is the step blurred by the noise, Phi((end - t) / sigma)
    for a high end, normalized over the window of values used."""
    reach = 4 * sigma
    near = values[np.abs(values - guess) < reach]
    if len(near) < CELL_POINTS:
        return guess, max(len(near), 1)
    grid = np.linspace(guess - reach, guess + reach, 257)
    step = grid[1] - grid[0]

    def cost(trials: np.ndarray) -> np.ndarray:
        density = ndtr(side * (trials[:, None] - near[None, :]) / sigma)
        total = ndtr(side * (trials[:, None] - grid[None, :]) / sigma).sum(axis=1) * step
        return -(np.log(np.maximum(density, 1e-300)).sum(axis=1) - len(near) * np.log(total))

    return best_trial(cost, np.arange(guess - 2 * sigma, guess + 2 * sigma + sigma / 16, sigma / 8)), len(near)


def _snap_planes(faces: list[_Face], reach: float, bounds: np.ndarray) -> None:
    """Faces facing one way within ``reach`` of one another moved onto one plane: a wall's where
    one is among them, else their precision-weighted mean. Faces of two boxes only where the boxes'
    ``bounds`` ((blocks, 2, 3) corners) come within ``reach``: boxes far apart keep their own
    planes even where they line up (a column of balconies), whose edges in line the wall's ear
    clipping does not always survive."""
    def close(a: int, b: int) -> bool:
        return a < 0 or b < 0 or bool(np.all(bounds[a, 0] <= bounds[b, 1] + reach) and
                                      np.all(bounds[b, 0] <= bounds[a, 1] + reach))

    pairs = [(i, j) for i in range(len(faces)) for j in range(i + 1, len(faces))
             # a box's own faces are its shape; walls are not snapped to each other
             if faces[i].block != faces[j].block and max(faces[i].block, faces[j].block) >= 0
             and faces[i].normal @ faces[j].normal > PARALLEL and _near(faces[i], faces[j], reach)
             and close(faces[i].block, faces[j].block)]
    label = connected_labels(len(faces), np.array(pairs, dtype=np.int64))
    clusters: dict[int, list[_Face]] = {}
    for i, face in enumerate(faces):
        clusters.setdefault(int(label[i]), []).append(face)
    for members in clusters.values():
        walls = [f for f in members if f.block < 0]
        if walls:
            normal, offset = walls[0].normal, walls[0].offset
        else:
            weights = np.array([f.precision for f in members])
            normal = members[0].normal   # the boxes' axes are their walls': one direction
            offset = float(np.average([f.normal @ f.point for f in members], weights=weights))
        for face in members:
            if face.block >= 0:
                face.normal, face.offset = normal, offset


def _bounds(faces: list[_Face], blocks: int) -> np.ndarray:
    """(blocks, 2, 3) lowest and highest corners of each box. Its faces come in opposite pairs
    along three orthonormal axes (:func:`_box_faces`), so its corners are sums of the pairs' offsets
    along their axes; snapped faces keep a wall's axes, so the sums hold after snapping too."""
    bounds = np.zeros((blocks, 2, 3))
    for k in range(blocks):
        own = [f for f in faces if f.block == k]
        axes = np.array([own[j].normal for j in (0, 2, 4)])
        ends = np.array([[own[j].offset, -own[j + 1].offset] for j in (0, 2, 4)])   # along each axis
        corners = np.array([[ends[0, a], ends[1, b], ends[2, c]] for a in (0, 1) for b in (0, 1) for c in (0, 1)]) @ axes
        bounds[k] = corners.min(axis=0), corners.max(axis=0)
    return bounds


def _near(a: _Face, b: _Face, reach: float) -> bool:
    """Each face's point within ``reach`` of the other's plane."""
    return abs(a.normal @ b.point - a.offset) < reach and abs(b.normal @ a.point - b.offset) < reach


def _touching(parts: dict[int, ConvexPart]) -> list[list[int]]:
    """Groups of blocks that overlap or touch (chains of them)."""
    keys = sorted(parts)
    label = connected_labels(len(keys), np.array([(i, j) for i in range(len(keys)) for j in range(i + 1, len(keys))
                                                  if _meet(parts[keys[i]], parts[keys[j]])], dtype=np.int64))
    groups: dict[int, list[int]] = {}
    for i, k in enumerate(keys):
        groups.setdefault(int(label[i]), []).append(k)
    return list(groups.values())


def _meet(a: ConvexPart, b: ConvexPart) -> bool:
    """Whether two convex parts share a point (within round-off): one linear feasibility problem."""
    lows = [np.min(np.concatenate([f.ring for f in p.faces]), axis=0) for p in (a, b)]
    highs = [np.max(np.concatenate([f.ring for f in p.faces]), axis=0) for p in (a, b)]
    if np.any(lows[0] > highs[1] + 1e-6) or np.any(lows[1] > highs[0] + 1e-6):
        return False
    halfspaces = a.halfspaces + b.halfspaces
    matrix = np.array([h.normal for h in halfspaces])
    bounds = np.array([h.offset for h in halfspaces]) + 1e-6
    return bool(linprog(np.zeros(3), A_ub=matrix, b_ub=bounds, bounds=[(None, None)] * 3).success)


def _cut_in(model: tuple, parts: list[ConvexPart], name: str, plane: Plane, prefix: str) -> tuple | None:
    """(vertices, faces, groups, objects) with the union of ``parts`` standing on the wall ``name``
    (``plane``): its surface less its faces on the wall, its footprint a hole in the wall; None
    unless the result is closed by index."""
    pieces = [p for p in union_pieces(parts)
              if not (p.normal @ plane.normal < -PARALLEL and abs(p.offset + plane.offset) < ON_PLANE)]
    if not pieces:
        return None
    block = surface_mesh(pieces, [])
    vertices, faces, groups, objects = model
    start = len(vertices)
    loops = [loop + start for loop in boundary_loops(block)]
    joined = np.concatenate([vertices, block.vertices])
    if not loops or any(np.abs(joined[loop] @ plane.normal - plane.offset).max() > 10 * ON_PLANE for loop in loops):
        return None
    cut = with_holes((joined, faces, groups, objects), name, plane, loops)
    if cut is None:
        return None
    joined, faces, groups, objects = cut
    # one object per plane of the boxes (a face's pieces may be split into strips, and boxes
    # snapped onto one plane continue each other's faces)
    planes = [(h.normal, h.offset) for part in parts for h in part.halfspaces]
    for face in block.faces:
        corners = block.vertices[face]
        normal = newell_normal(corners)
        # the first of equal planes: boxes snapped onto one plane share its name
        which = next((k for k, (n, d) in enumerate(planes)
                      if n @ normal > PARALLEL and np.abs(corners @ n - d).max() < 10 * ON_PLANE), None)
        if which is None:
            return None
        faces.append(face + start)
        groups.append("balcony")
        objects.append(f"{prefix}_{which}")
    if not closed_by_index(PolygonMesh(joined, faces, groups, objects)):
        return None
    return joined, faces, groups, objects
