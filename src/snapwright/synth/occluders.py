"""Occluders in front of the facades of a synthetic photo network: trees, parked cars, street lamps.

Texturing from photos (issue 11) has to leave out what stands between a camera and the wall; these
objects give it something to leave out. Each occluder is one or two convex polyhedra
(:class:`snapwright.synth.parts.ConvexPart`, every face planar), standing on the ground (z = 0):

* ``tree``: a hexagonal trunk and a crown bounded by the tangent planes of an ellipsoid at about
  thirty seeded directions (bark, foliage);
* ``car``: a box with a sloped bonnet, windscreen, rear window and side windows cut off it by four
  more planes (paint of a seeded colour, dark glass), parallel to its facade;
* ``pole``: an octagonal street lamp with a small box lamp head (painted metal).

Placement (:func:`place_occluders`): in front of a window or door (else anywhere along a wall),
1.5 to 4 m out from its facade with a little sideways jitter, the front facade and the facades
facing the sun drawn more often (so that occluder shadows fall on walls); a draw is kept when its footprint stays
0.25 m clear of the building's footprint (roof overhangs and balconies included), 0.3 m clear of
the occluders already placed and 1.5 m clear of every camera. The photographer walks at least
6 m from the building, so each occluder hides part of a facade from the shots behind it and
from no shot on the other side.

In the scene (:func:`add_occluders`) occluder faces carry truth index -1 and the label
``occluder``; they cast shadows and hide points like any face, but the sparse cloud takes no
feature points on them (:func:`snapwright.synth.photos.feature_candidates` leaves them out), so
a model reconstructed from the cloud has no occluders and the texturing tests compare with the
building's albedo alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.ops import unary_union

from snapwright.errors import SnapwrightError
from snapwright.geometry import newell_normal, plane_frame
from snapwright.io.mesh import PolygonMesh
from snapwright.synth.parts import ConvexPart, Halfspace
from snapwright.synth.render import Scene
from snapwright.synth.textures import Palette, bake

KINDS = ("tree", "car", "pole")
DISTANCE = (1.5, 4.0)        # metres from the facade to the occluder's centre
BUILDING_CLEARANCE = 0.25    # metres between an occluder's footprint and the building's
OCCLUDER_CLEARANCE = 0.3     # between two occluders
CAMERA_CLEARANCE = 1.5       # between an occluder and any camera
FRONT_WEIGHT = 3.0           # the front facade's anchors are drawn this much more often
SUNLIT_WEIGHT = 4.0          # and so are those of facades facing the sun (within 60 degrees)
ATTEMPTS = 200               # draws per occluder before giving up
CAR_PAINTS = ((0.55, 0.08, 0.07), (0.12, 0.20, 0.42), (0.80, 0.80, 0.78), (0.16, 0.16, 0.17), (0.45, 0.47, 0.48))


@dataclass
class Occluder:
    """One occluder: its kind, ground position (x, y), heading (radians, its length along the
    facade for cars), the convex parts (face labels are material names, ``bottom`` faces are not
    rendered) and, once in a scene, its scene faces."""

    kind: str
    position: np.ndarray
    heading: float
    parts: list[ConvexPart]
    paint: tuple[float, float, float] | None = None
    faces: list[int] = field(default_factory=list)

    @property
    def vertices(self) -> np.ndarray:
        return np.concatenate([face.ring for part in self.parts for face in part.faces])

    @property
    def height(self) -> float:
        return float(self.vertices[:, 2].max())

    def footprint(self) -> shapely.Polygon:
        """The convex hull of the occluder seen from above."""
        return shapely.MultiPoint(self.vertices[:, :2]).convex_hull

    def as_dict(self) -> dict:
        return {"kind": self.kind, "position": [round(float(x), 4) for x in self.position],
                "heading_degrees": round(float(np.degrees(self.heading)), 3), "height": round(self.height, 4),
                "faces": len(self.faces)}


def _vertical_prism(xy: np.ndarray, radius: float, sides: int, z0: float, z1: float, material: str,
                    turn: float = 0.0) -> ConvexPart:
    """A regular ``sides``-gon prism around ``xy`` from z0 to z1, its sides of ``material``."""
    halfspaces = [Halfspace.through((0, 0, z0), (0, 0, -1), "bottom"),
                  Halfspace.through((0, 0, z1), (0, 0, 1), material)]
    apothem = radius * np.cos(np.pi / sides)
    for k in range(sides):
        a = turn + 2 * np.pi * k / sides
        normal = np.array([np.cos(a), np.sin(a), 0.0])
        halfspaces.append(Halfspace.through((*(xy + apothem * normal[:2]), 0), normal, material))
    return ConvexPart(halfspaces, material)


def _tree(xy: np.ndarray, rng: np.random.Generator) -> Occluder:
    trunk_height, trunk_radius = rng.uniform(1.8, 2.6), rng.uniform(0.12, 0.2)
    radius = rng.uniform(1.0, 1.6)
    tall = radius * rng.uniform(1.0, 1.3)
    centre = np.array([*xy, trunk_height + 0.75 * tall])
    # tangent planes of the ellipsoid at a Fibonacci spiral of directions, jittered
    count = 30
    k = np.arange(count) + 0.5
    z = 1 - 2 * k / count
    azimuth = np.pi * (1 + 5 ** 0.5) * k + rng.uniform(0, 2 * np.pi)
    directions = np.column_stack([np.sqrt(1 - z ** 2) * np.cos(azimuth), np.sqrt(1 - z ** 2) * np.sin(azimuth), z])
    directions += rng.normal(0, 0.08, directions.shape)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    axes = np.array([radius, radius, tall])
    crown = [Halfspace.through(centre + axes * d, d / axes, "foliage") for d in directions]
    trunk = _vertical_prism(xy, trunk_radius, 6, 0.0, centre[2], "bark", rng.uniform(0, np.pi))
    return Occluder("tree", np.asarray(xy, float), 0.0, [trunk, ConvexPart(crown, "crown")])


def _car(xy: np.ndarray, heading: float, rng: np.random.Generator) -> Occluder:
    length, width, height = rng.uniform(3.9, 4.6), rng.uniform(1.7, 1.85), rng.uniform(1.4, 1.55)
    belt = 0.9                                                       # where the glass starts
    along = np.array([np.cos(heading), np.sin(heading), 0.0])
    across = np.array([-along[1], along[0], 0.0])
    up = np.array([0.0, 0.0, 1.0])
    base = np.array([*xy, 0.0])

    def plane(point, normal, material):                               # car frame -> world
        p = base + point[0] * along + point[1] * across + point[2] * up
        return Halfspace.through(p, normal[0] * along + normal[1] * across + normal[2] * up, material)

    half_l, half_w = length / 2, width / 2
    halfspaces = [plane((0, 0, 0), (0, 0, -1), "bottom"), plane((0, 0, height), (0, 0, 1), "car"),
                  plane((half_l, 0, 0), (1, 0, 0), "car"), plane((-half_l, 0, 0), (-1, 0, 0), "car"),
                  plane((0, half_w, 0), (0, 1, 0), "car"), plane((0, -half_w, 0), (0, -1, 0), "car")]
    # the bonnet and windscreen: one plane from the nose at belt height to the roof 1.6 m back;
    # the rear window from the tail at belt height to the roof 0.9 m in; side glass leaning in
    for x_belt, x_roof in ((half_l, half_l - 1.6), (-half_l, -half_l + 0.9)):
        run, rise = x_roof - x_belt, height - belt
        bonnet = np.array([-rise * np.sign(run), 0.0, abs(run)])
        halfspaces.append(plane((x_belt, 0, belt), bonnet, "car_glass"))
    for side in (1, -1):
        halfspaces.append(plane((0, side * half_w, belt), (0, side * (height - belt), 0.18), "car_glass"))
    paint = CAR_PAINTS[int(rng.integers(len(CAR_PAINTS)))]
    return Occluder("car", np.asarray(xy, float), heading, [ConvexPart(halfspaces, "car")], paint=paint)


def _pole(xy: np.ndarray, heading: float, rng: np.random.Generator) -> Occluder:
    height, radius = rng.uniform(3.5, 5.5), rng.uniform(0.06, 0.08)
    pole = _vertical_prism(xy, radius, 8, 0.0, height, "metal")
    head = _vertical_prism(xy, 0.22, 4, height, height + 0.16, "metal", heading + np.pi / 4)
    return Occluder("pole", np.asarray(xy, float), heading, [pole, head])


def building_footprint(truth: PolygonMesh) -> shapely.Geometry:
    """The building seen from above: every face that is not vertical (roofs with their overhangs,
    balcony slabs, the ground faces) projected onto the ground, united."""
    pieces = []
    for i in range(len(truth.faces)):
        ring = truth.face_points(i)
        if abs(newell_normal(ring)[2]) > 1e-6:
            pieces.append(shapely.Polygon(ring[:, :2]).buffer(0))
    return unary_union(pieces)


def _anchors(truth: PolygonMesh, sun: np.ndarray | None) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, float]]:
    """Where occluders may go: per vertical wall, window or door face (start, end) of its
    horizontal extent, its outward normal (x, y) and the weight it is drawn with."""
    towards_sun = None if sun is None else np.asarray(sun[:2], float) / max(np.hypot(*sun[:2]), 1e-9)
    out = []
    for i, label in enumerate(truth.groups):
        if label not in ("wall", "window", "door"):
            continue
        ring = truth.face_points(i)
        normal = newell_normal(ring)
        if abs(normal[2]) > 1e-6:
            continue
        tangent = np.array([-normal[1], normal[0]])
        along = ring[:, :2] @ tangent
        start, end = ring[np.argmin(along), :2], ring[np.argmax(along), :2]
        if np.linalg.norm(end - start) < 0.5:
            continue                                    # reveals and other slivers
        size = 2.0 if label != "wall" else 0.25 * np.linalg.norm(end - start)    # openings first, walls by length
        outward = normal[:2] / np.linalg.norm(normal[:2])
        weight = (FRONT_WEIGHT if outward[1] < -0.9 else 1.0) * size
        if towards_sun is not None and outward @ towards_sun > 0.5:
            weight *= SUNLIT_WEIGHT
        out.append((start, end, outward, weight))
    return out


def place_occluders(truth: PolygonMesh, count: int, cameras: np.ndarray, seed: int, sun: np.ndarray | None = None
                    ) -> list[Occluder]:
    """``count`` seeded occluders in front of the facades of ``truth``, clear of it, of each other
    and of the (N, 3) camera centres (see the module docstring), preferring facades that face
    ``sun`` (a unit vector towards it, if given); kinds in turn (tree, car, pole) from a seeded
    start. Refused, naming --occluders, when they do not all fit."""
    rng = np.random.default_rng([seed, 7600])
    anchors = _anchors(truth, sun)
    if count and not anchors:
        raise SnapwrightError("the building has no vertical wall to stand occluders in front of", "--occluders")
    weights = np.array([a[3] for a in anchors])
    keep_out = building_footprint(truth).buffer(BUILDING_CLEARANCE)
    cameras_xy = shapely.MultiPoint(np.asarray(cameras)[:, :2]) if len(cameras) else shapely.MultiPoint()
    start = int(rng.integers(len(KINDS)))
    placed: list[Occluder] = []
    taken = shapely.GeometryCollection()          # the placed footprints, grown by OCCLUDER_CLEARANCE
    for k in range(count):
        kind = KINDS[(start + k) % len(KINDS)]
        for _ in range(ATTEMPTS):
            a, b, normal, _ = anchors[int(rng.choice(len(anchors), p=weights / weights.sum()))]
            tangent = np.array([-normal[1], normal[0]])
            xy = a + rng.uniform(0.0, 1.0) * (b - a) + rng.uniform(-0.3, 0.3) * tangent
            xy = xy + rng.uniform(*DISTANCE) * normal
            heading = float(np.arctan2(tangent[1], tangent[0]) + rng.normal(0, np.radians(4)))
            centre = shapely.Point(xy)
            if centre.intersects(taken) or centre.intersects(keep_out):    # cheap: before building it
                continue
            occluder = _tree(xy, rng) if kind == "tree" else _car(xy, heading, rng) if kind == "car" \
                else _pole(xy, heading, rng)
            shape = occluder.footprint()
            if shape.intersects(keep_out) or shape.intersects(taken) or \
                    shape.buffer(CAMERA_CLEARANCE).intersects(cameras_xy):
                continue
            placed.append(occluder)
            taken = taken.union(shape.buffer(OCCLUDER_CLEARANCE))
            break
        else:
            raise SnapwrightError(f"only {len(placed)} of the {count} asked fit between the facades and the "
                                  "photographer's path", "--occluders")
    return placed


def add_occluders(scene: Scene, occluders: list[Occluder], palette: Palette, seed: int) -> None:
    """Add every occluder's faces (all but their bottoms) to ``scene``, each face with a texture of
    its material baked on its own plane, label ``occluder``; fills ``Occluder.faces``."""
    rng = np.random.default_rng([seed, 7610])
    for occluder in occluders:
        for part in occluder.parts:
            for face in part.faces:
                if face.label == "bottom":
                    continue
                u_axis, v_axis = plane_frame(face.normal)
                ring_uv = np.column_stack([face.ring @ u_axis, face.ring @ v_axis])
                options = {"paint": occluder.paint} if face.label == "car" else {}
                texture = bake(face.label, face.normal, face.offset, u_axis, v_axis, [ring_uv], palette, rng,
                               **options)
                occluder.faces.append(len(scene.rings))
                scene.add_faces([face.ring], texture, label="occluder")
