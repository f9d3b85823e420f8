"""A CPU ray caster for photos of planar polygon scenes: exact rays (lens distortion included),
the nearest polygon per ray by Embree (through trimesh), albedo from baked textures, simple light.

A :class:`Scene` is the truth building plus its surroundings, every face planar and textured:
the building's faces (its downward ground faces left out: the ground plane covers them) and
environment faces (the ground plane: paving, then grass). Environment faces carry truth index
-1; occluders for texturing tests (trees, cars, poles: :mod:`snapwright.synth.occluders`) are
more environment faces, added by :meth:`Scene.add_faces` with their textures.

Rendering a shot (:func:`render`):

1. one ray through every pixel centre (``Shot.ray``: distortion removed exactly), and four more
   per pixel where the face seen changes between neighbours (edge anti-aliasing);
2. the first triangle each ray hits (Embree), mapped to its planar face; the hit point from the
   face's plane in float64, so it lies on the truth surface to rounding;
3. albedo: the face's texture, trilinear at the pixel's footprint on the surface;
4. light (:class:`Lighting`, :func:`irradiance`): ambient + sun x max(0, n . s) x visibility,
   times the photo's exposure gain and per-channel white balance; ``visibility``
   (:func:`sun_visibility`) is 1, or with ``Lighting.shadows`` a hard cast shadow: one ray per lit
   hit point, lifted 1 mm off its face, towards the sun through the same scene (every face casts,
   occluders included; the 2 x 2 edge samples soften shadow edges that coincide with face edges);
   sky where no face is hit.

The result keeps the albedo image (the truth for texturing), the face index and the depth
(camera z) of every pixel centre, so tests and texturing can compare against exact values;
:meth:`Scene.albedo`, :func:`irradiance` and :meth:`Scene.unoccluded` give the same truth at any
surface point.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime, timezone

import cv2
import numpy as np
import trimesh

from snapwright.errors import SnapwrightError
from snapwright.geometry import newell_normal, plane_frame, triangulate_polygon
from snapwright.io.mesh import PolygonMesh
from snapwright.photo.network import Camera, Shot
from snapwright.synth.textures import Palette, Texture, bake

PAVED = 2.5   # metres of paving around the building's bounding box
SHADOW_LIFT = 1e-3   # metres a shadow ray starts off its face: well above Embree's float32 error


@dataclass
class Lighting:
    """Light of one photo. ``sun``: unit vector towards the sun; irradiance = ambient + sun_strength
    x max(0, n . sun) x visibility; ``exposure``: the camera's gain on top (1 = nominal);
    ``white_balance``: (3,) RGB gains on top of that; ``shadows``: cast shadows (sun_visibility)."""

    sun: np.ndarray = field(default_factory=lambda: sun_direction(150.0, 40.0))
    ambient: float = 0.55
    sun_strength: float = 0.5
    exposure: float = 1.0
    shadows: bool = False
    white_balance: np.ndarray = field(default_factory=lambda: np.ones(3, np.float32))

    @property
    def gain(self) -> np.ndarray:
        """(3,) the photo's RGB gain: exposure x white balance (pixel = albedo x irradiance x gain)."""
        return self.exposure * np.asarray(self.white_balance, np.float64)

    def as_dict(self) -> dict:
        return {"sun": [round(float(x), 6) for x in self.sun], "ambient": self.ambient,
                "sun_strength": self.sun_strength, "exposure": round(float(self.exposure), 6),
                "white_balance": [round(float(x), 6) for x in self.white_balance],
                "gain": [round(float(x), 6) for x in self.gain], "shadows": self.shadows}


def sun_direction(azimuth: float, elevation: float) -> np.ndarray:
    """Unit vector towards the sun from its azimuth (degrees clockwise from north, +y; east is +x)
    and elevation (degrees above the horizon)."""
    a, e = np.radians(azimuth), np.radians(elevation)
    return np.array([np.cos(e) * np.sin(a), np.cos(e) * np.cos(a), np.sin(e)])


def solar_direction(when: datetime, latitude: float, longitude: float) -> np.ndarray:
    """Unit vector (east, north, up) towards the sun at UTC time ``when`` seen from ``latitude``,
    ``longitude`` (degrees, east positive): declination and equation of time by Spencer's (1971)
    Fourier series in the fractional year, good to a few tenths of a degree."""
    when = when.astimezone(timezone.utc)
    hours = when.hour + when.minute / 60 + when.second / 3600
    year = 2 * np.pi / 365 * (when.timetuple().tm_yday - 1 + (hours - 12) / 24)
    harmonics = np.array([1, np.cos(year), np.sin(year), np.cos(2 * year), np.sin(2 * year),
                          np.cos(3 * year), np.sin(3 * year)])
    declination = harmonics @ [0.006918, -0.399912, 0.070257, -0.006758, 0.000907, -0.002697, 0.00148]
    equation_of_time = 229.18 * (harmonics[:5] @ [0.000075, 0.001868, -0.032077, -0.014615, -0.040849])
    solar_minutes = hours * 60 + equation_of_time + 4 * longitude
    hour_angle = np.radians(solar_minutes / 4 - 180)
    phi = np.radians(latitude)
    east = -np.cos(declination) * np.sin(hour_angle)
    north = np.cos(phi) * np.sin(declination) - np.sin(phi) * np.cos(declination) * np.cos(hour_angle)
    up = np.sin(phi) * np.sin(declination) + np.cos(phi) * np.cos(declination) * np.cos(hour_angle)
    return np.array([east, north, up]) / np.linalg.norm([east, north, up])


@dataclass
class Scene:
    """Planar textured faces. Per face: its 3D ring, plane (normal, offset), texture index, the
    index of the truth face it is (-1: environment) and a label."""

    rings: list[np.ndarray] = field(default_factory=list)
    normals: list[np.ndarray] = field(default_factory=list)
    offsets: list[float] = field(default_factory=list)
    texture_of: list[int] = field(default_factory=list)
    truth_face: list[int] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)
    textures: list[Texture] = field(default_factory=list)
    _mesh: trimesh.Trimesh | None = None
    _triangle_face: np.ndarray | None = None

    def add_faces(self, rings: list[np.ndarray], texture: Texture, *, truth_faces: list[int] | None = None,
                  label: str = "") -> None:
        """Add planar faces (all on ``texture``'s plane) that share one texture."""
        index = len(self.textures)
        self.textures.append(texture)
        for k, ring in enumerate(rings):
            texture.faces.append(len(self.rings))
            self.rings.append(np.asarray(ring, np.float64))
            self.normals.append(texture.normal)
            self.offsets.append(texture.offset)
            self.texture_of.append(index)
            self.truth_face.append(-1 if truth_faces is None else int(truth_faces[k]))
            self.labels.append(label)
        self._mesh = None

    @property
    def mesh(self) -> trimesh.Trimesh:
        """All faces as one triangle mesh for ray casting (built once)."""
        if self._mesh is None:
            vertices, triangles, owner, start = [], [], [], 0
            for i, ring in enumerate(self.rings):
                local = triangulate_polygon(ring)
                vertices.append(ring)
                triangles.append(local + start)
                owner.append(np.full(len(local), i))
                start += len(ring)
            self._mesh = trimesh.Trimesh(np.concatenate(vertices), np.concatenate(triangles), process=False)
            self._triangle_face = np.concatenate(owner)
        return self._mesh

    def albedo(self, points: np.ndarray, faces: np.ndarray, footprint: np.ndarray | float = 0.0) -> np.ndarray:
        """(N, 3) float32 true albedo in [0, 1] of (N, 3) points on scene ``faces``, filtered to
        ``footprint`` metres (0: the finest texels), the values :func:`render` lights."""
        points, faces = np.asarray(points, np.float64).reshape(-1, 3), np.asarray(faces, np.int64).ravel()
        footprint = np.broadcast_to(np.asarray(footprint, np.float64), len(points))
        textures = np.asarray(self.texture_of)[faces]
        out = np.zeros((len(points), 3), np.float32)
        for t in np.unique(textures):
            at = np.flatnonzero(textures == t)
            texture = self.textures[t]
            out[at] = texture.sample(texture.uv(points[at]), footprint[at])
        return out

    def unoccluded(self, center: np.ndarray, points: np.ndarray, tolerance: float = 2e-3) -> np.ndarray:
        """(N,) bool: the ray from ``center`` to each of the (N, 3) surface points reaches it before
        any face (within ``tolerance`` metres and 1e-5 of the distance); whether it is in some
        camera's frame or facing it is the caller's test."""
        points = np.asarray(points, np.float64).reshape(-1, 3)
        offsets = points - center
        distance = np.linalg.norm(offsets, axis=1)
        seen = np.zeros(len(points), bool)
        at = np.flatnonzero(distance > 0)
        if len(at):
            origins = np.ascontiguousarray(np.broadcast_to(center, (len(at), 3)), dtype=np.float64)
            _, hit = self.cast(origins, offsets[at] / distance[at, None])
            seen[at] = hit >= distance[at] * (1 - 1e-5) - tolerance
        return seen

    def scene_faces(self, truth_faces: np.ndarray) -> np.ndarray:
        """The scene face of each truth face index (the renderer leaves the downward ground faces
        out: those are refused, naming the index)."""
        index = {k: f for f, k in enumerate(self.truth_face) if k >= 0}
        missing = [int(k) for k in np.ravel(truth_faces) if int(k) not in index]
        if missing:
            raise SnapwrightError("is not a rendered truth face (ground faces and unknown indices are not)",
                                  f"truth face {missing[0]}")
        return np.array([index[int(k)] for k in np.ravel(truth_faces)], np.int64)

    def cast(self, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The face (-1: none) and the distance along each unit ray to its first hit."""
        triangles = self.mesh.ray.intersects_first(origins, directions)
        face = np.where(triangles >= 0, self._triangle_face[np.maximum(triangles, 0)], -1)
        normals = np.asarray(self.normals)[np.maximum(face, 0)]
        offsets = np.asarray(self.offsets)[np.maximum(face, 0)]
        with np.errstate(divide="ignore", invalid="ignore"):
            distance = (offsets - np.einsum("ij,ij->i", normals, origins)) / np.einsum("ij,ij->i", normals, directions)
        distance = np.where(face >= 0, distance, np.inf)
        return face, distance


def building_scene(truth: PolygonMesh, seed: int, *, surroundings: float = 20.0) -> Scene:
    """The truth model, textured by label (see :mod:`snapwright.synth.textures` for the materials),
    on a ground plane: paving and grass in detail up to ``surroundings`` metres from the building's
    bounding box, coarse grass beyond, out to ten times that."""
    palette = Palette.from_seed(seed)
    rng = np.random.default_rng([seed, 7200])
    materials = face_materials(truth, palette)
    groups: dict[tuple, list[int]] = {}
    for i, material in enumerate(materials):
        if material is None:
            continue
        normal = newell_normal(truth.face_points(i))
        offset = float(normal @ truth.face_points(i).mean(axis=0))
        per_face = material in ("window", "door", "reveal")   # small faces: a texture each
        key = (material, i) if per_face else (material, *np.round(normal, 5), round(offset, 4))
        groups.setdefault(key, []).append(i)
    scene = Scene()
    for key, faces in groups.items():
        material = key[0]
        rings = [truth.face_points(i) for i in faces]
        normal = newell_normal(rings[0])
        offset = float(np.mean([normal @ ring.mean(axis=0) for ring in rings]))
        u_axis, v_axis = plane_frame(normal)
        rings_uv = [np.column_stack([ring @ u_axis, ring @ v_axis]) for ring in rings]
        texture = bake(material, normal, offset, u_axis, v_axis, rings_uv, palette, rng)
        scene.add_faces(rings, texture, truth_faces=faces, label=truth.groups[faces[0]])
    (x0, y0, _), (x1, y1, _) = truth.bounds
    normal = np.array([0.0, 0.0, 1.0])
    u_axis, v_axis = plane_frame(normal)
    # the ground: paving around the building, grass in detail up to ``surroundings``, coarse grass
    # beyond, out to the horizon; each ring of rectangles shares one texture
    paved = (x0 - PAVED, y0 - PAVED, x1 + PAVED, y1 + PAVED)
    near = (x0 - surroundings, y0 - surroundings, x1 + surroundings, y1 + surroundings)
    reach = 10 * surroundings + max(x1 - x0, y1 - y0)
    far = (x0 - reach, y0 - reach, x1 + reach, y1 + reach)
    rings = [[_rectangle(paved)], _frame(paved, near), _frame(near, far)]
    for material, faces, texel in (("paving", rings[0], None), ("grass", rings[1], None), ("grass", rings[2], 0.5)):
        texture = bake(material, normal, 0.0, u_axis, v_axis, [r[:, :2] for r in faces], palette, rng, texel=texel)
        scene.add_faces(faces, texture, label="ground")
    return scene


def _rectangle(extent: tuple[float, float, float, float]) -> np.ndarray:
    """(4, 3) anticlockwise ring of the rectangle (x0, y0, x1, y1) at z = 0 (facing up)."""
    x0, y0, x1, y1 = extent
    return np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]], dtype=np.float64)


def _frame(inside: tuple[float, float, float, float], outside: tuple[float, float, float, float]
           ) -> list[np.ndarray]:
    """Four rectangles covering ``outside`` less ``inside`` (both (x0, y0, x1, y1))."""
    a, b = inside, outside
    return [_rectangle((b[0], b[1], b[2], a[1])), _rectangle((b[0], a[3], b[2], b[3])),
            _rectangle((b[0], a[1], a[0], a[3])), _rectangle((a[2], a[1], b[2], a[3]))]


def face_materials(truth: PolygonMesh, palette: Palette) -> list[str | None]:
    """The material of every truth face (None: not rendered, the downward ground faces).

    walls: brick when the normal is mostly along the palette's brick axis, plaster otherwise;
    the sides of openings (wall faces sharing an edge with a window or door pane) are reveals;
    roofs: tiles when sloped, gravel when flat.
    """
    pane_vertices = set()
    for face, group in zip(truth.faces, truth.groups):
        if group in ("window", "door"):
            pane_vertices.update(int(k) for k in face)
    materials: list[str | None] = []
    for i, (face, group) in enumerate(zip(truth.faces, truth.groups)):
        normal = newell_normal(truth.vertices[face])
        if group == "ground":
            materials.append(None)
        elif group in ("window", "door", "balcony"):
            materials.append(group)
        elif group == "roof":
            materials.append("tiles" if abs(normal[2]) < 0.985 else "flat_roof")
        elif sum(int(k) in pane_vertices for k in face) >= 2:
            materials.append("reveal")
        else:
            axis = int(np.argmax(np.abs(normal[:2])))
            materials.append("brick" if axis == palette.brick_axis else "plaster")
    return materials


@dataclass
class Render:
    """One rendered photo. ``image``: (H, W, 3) uint8 RGB; ``albedo``: (H, W, 3) float32 in [0, 1]
    (no light); ``face``: (H, W) scene face seen at each pixel centre (-1: sky); ``depth``: (H, W)
    camera z of that hit in metres (inf: sky)."""

    image: np.ndarray
    albedo: np.ndarray
    face: np.ndarray
    depth: np.ndarray


_RAY_CACHE: dict[tuple, np.ndarray] = {}


def camera_rays(camera: Camera) -> np.ndarray:
    """(H, W, 2) undistorted normalised coordinates of every pixel centre (cached per camera).

    The inverse distortion is solved on a grid every 8 pixels, interpolated, and refined at every
    pixel by fixed-point steps until it reproduces the pixel to 1e-6 pixels."""
    key = (camera.model, camera.width, camera.height, camera.params)
    if key not in _RAY_CACHE:
        w, h = camera.width, camera.height
        step = 8
        gj, gi = np.meshgrid(np.arange(0, w + step, step) + 0.5, np.arange(0, h + step, step) + 0.5)
        coarse = camera.undistort(camera.normalised(np.column_stack([gj.ravel(), gi.ravel()])))
        coarse = coarse.reshape(gj.shape + (2,)).astype(np.float32)
        fine = cv2.resize(coarse, (coarse.shape[1] * step, coarse.shape[0] * step), interpolation=cv2.INTER_LINEAR)
        # cv2.resize puts coarse sample k at fine position k * step + (step - 1) / 2; shift to k * step
        offset = (step - 1) / 2
        j, i = np.meshgrid(np.arange(w) + offset, np.arange(h) + offset)
        xy = np.column_stack([fine[..., 0][i.astype(int), j.astype(int)].ravel(),
                              fine[..., 1][i.astype(int), j.astype(int)].ravel()]).astype(np.float64)
        target = camera.normalised(np.column_stack([(np.arange(w) + 0.5)[None, :].repeat(h, 0).ravel(),
                                                    (np.arange(h) + 0.5)[:, None].repeat(w, 1).ravel()]))
        for _ in range(20):
            residual = target - camera.distort(xy)
            xy = xy + residual
            if np.abs(residual).max() * camera.K[0, 0] < 1e-6:
                break
        if len(_RAY_CACHE) > 4:
            _RAY_CACHE.clear()
        _RAY_CACHE[key] = xy.reshape(h, w, 2)
    return _RAY_CACHE[key]


def sun_visibility(scene: Scene, points: np.ndarray, faces: np.ndarray, lighting: Lighting) -> np.ndarray:
    """(N,) fraction of the sun each point on scene ``faces`` sees: 1 without ``lighting.shadows``;
    with them 0 where a ray from the point (lifted SHADOW_LIFT off its face) towards the sun hits
    any face (hard shadows). Points facing away from the sun need no ray: their sun term is 0."""
    visible = np.ones(len(points))
    if not lighting.shadows or len(points) == 0:
        return visible
    normals = np.asarray(scene.normals)[faces]
    at = np.flatnonzero(normals @ lighting.sun > 0)
    if len(at):
        origins = points[at] + SHADOW_LIFT * normals[at]
        directions = np.ascontiguousarray(np.broadcast_to(lighting.sun, origins.shape), dtype=np.float64)
        visible[at] = ~scene.mesh.ray.intersects_any(np.ascontiguousarray(origins), directions)
    return visible


def irradiance(scene: Scene, points: np.ndarray, faces: np.ndarray, lighting: Lighting) -> np.ndarray:
    """(N,) float32 light falling on (N, 3) points of scene ``faces`` before the camera's gain:
    ambient + sun_strength x max(0, n . sun) x sun visibility."""
    points, faces = np.asarray(points, np.float64).reshape(-1, 3), np.asarray(faces, np.int64).ravel()
    normals = np.asarray(scene.normals)[faces].reshape(-1, 3)
    sun = np.maximum(normals @ lighting.sun, 0) * sun_visibility(scene, points, faces, lighting)
    return (lighting.ambient + lighting.sun_strength * sun).astype(np.float32)


def render(scene: Scene, shot: Shot, lighting: Lighting | None = None, *, antialias: bool = True) -> Render:
    """Render ``shot`` of ``scene`` (see the module docstring). ``lighting`` None: the default light."""
    lighting = lighting or Lighting()
    camera = shot.camera
    h, w = camera.height, camera.width
    xy = camera_rays(camera).reshape(-1, 2)
    pixel_angle = 1.0 / camera.K[0, 0]
    colour, albedo, face, depth = _shade(scene, shot, xy, lighting, pixel_angle)
    face = face.reshape(h, w)
    if antialias:
        edge = np.zeros((h, w), bool)
        edge[:, 1:] |= face[:, 1:] != face[:, :-1]
        edge[:, :-1] |= face[:, 1:] != face[:, :-1]
        edge[1:] |= face[1:] != face[:-1]
        edge[:-1] |= face[1:] != face[:-1]
        at = np.flatnonzero(edge)
        if len(at):
            grid = xy.reshape(h, w, 2)
            dx = np.gradient(grid, axis=1).reshape(-1, 2)[at]
            dy = np.gradient(grid, axis=0).reshape(-1, 2)[at]
            offsets = ((-0.25, -0.25), (0.25, -0.25), (-0.25, 0.25), (0.25, 0.25))
            sub = np.concatenate([xy[at] + sx * dx + sy * dy for sx, sy in offsets])
            c, a, _, _ = _shade(scene, shot, sub, lighting, pixel_angle)
            colour[at] = c.reshape(4, len(at), 3).mean(axis=0)
            albedo[at] = a.reshape(4, len(at), 3).mean(axis=0)
    image = np.clip(np.round(colour * 255), 0, 255).astype(np.uint8).reshape(h, w, 3)
    return Render(image, albedo.reshape(h, w, 3), face, depth.reshape(h, w).astype(np.float32))


def _shade(scene: Scene, shot: Shot, xy: np.ndarray, lighting: Lighting, pixel_angle: float
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Colour and albedo (N, 3) float32, face (N,) and camera depth (N,) of rays through (N, 2)
    undistorted normalised coordinates."""
    camera_dirs = np.column_stack([xy, np.ones(len(xy))])
    lengths = np.linalg.norm(camera_dirs, axis=1)
    directions = (camera_dirs @ shot.R) / lengths[:, None]
    origins = np.broadcast_to(shot.center, directions.shape)
    face, distance = scene.cast(np.ascontiguousarray(origins), directions)
    hit = face >= 0
    albedo = np.zeros((len(xy), 3), np.float32)
    colour = np.zeros((len(xy), 3), np.float32)
    points = shot.center + directions[hit] * distance[hit, None]
    normals = np.asarray(scene.normals)[face[hit]]
    cosine = np.abs(np.einsum("ij,ij->i", normals, directions[hit]))
    footprint = distance[hit] * pixel_angle / np.sqrt(np.maximum(cosine, 0.05))
    hit_albedo = scene.albedo(points, face[hit], footprint)
    albedo[hit] = hit_albedo
    light = irradiance(scene, points, face[hit], lighting)
    balance = np.asarray(lighting.white_balance, np.float32)
    colour[hit] = hit_albedo * light[:, None] * lighting.exposure * balance
    sky_dirs = directions[~hit]
    elevation = np.clip(sky_dirs[:, 2], 0, 1)[:, None]
    horizon, zenith = np.array([0.82, 0.87, 0.92], np.float32), np.array([0.42, 0.60, 0.86], np.float32)
    colour[~hit] = (horizon + (zenith - horizon) * np.sqrt(elevation)) * lighting.exposure * balance
    depth = np.where(hit, distance / lengths, np.inf)
    return colour, albedo, face, depth
