"""Synthetic photogrammetric networks: photos of a textured synthetic building from known cameras,
with the sparse, feature-like point cloud that structure from motion would have made of them.

* Cameras (:func:`photographer_shots`): a photographer walks around the building on a rounded
  rectangle at a distance that fits the building's height into the view, at eye height (1.5 to
  1.8 m), and takes about one photo in four from higher up (a ladder, a drone, a window across
  the street) looking down on the roof; every view aims between the nearest facade and the
  building's centre, with a few degrees of seeded jitter in position, heading, pitch and roll.
  Intrinsics like a real camera: square pixels, focal length from the horizontal field of view,
  the principal point slightly off the image centre, and (unless turned off) a mild OPENCV lens
  distortion (k1 = -0.05, k2 = 0.012, p1 = 2e-4, p2 = -1.5e-4) so undistortion is exercised.
* Photos: :func:`snapwright.synth.render.render`, with a per-photo exposure gain and (optionally)
  per-photo white-balance gains (:func:`photo_lighting`), so that texture seams carry brightness
  and colour steps; where the extremes would saturate the brightest albedo under the brightest
  sun, the network's gains are scaled down together (never with the defaults: 0.1 under the
  default sun).
* Sun (``sun_shadows``, :func:`seeded_sun`): a seeded site (latitude, longitude) and UTC time
  whose solar position has the sun 25 to 60 degrees high and within 60 degrees of facing the
  front facade (-y is south), photos taken a few seconds apart (each with its own sun vector),
  and cast shadows (:func:`snapwright.synth.render.sun_visibility`).
* Occluders (``occluders``, :mod:`snapwright.synth.occluders`): trees, parked cars and street
  lamps between the photographer's path and the facades; they hide points and cast shadows but
  take no feature points themselves.
* Points (:func:`feature_candidates`, :func:`sparse_points`): corners of the albedo textures
  (OpenCV's minimum-eigenvalue corner measure on each texture's mip levels nearest 1 and 4 cm per
  texel, local maxima above an absolute threshold: mortar crossings, tile corners, window frames,
  door panels, slab joints; a coarse corner only where no finer one is near) and the corners of
  window and door panes, so uniform plaster gets next to none — the holes real photogrammetry has.
  A corner becomes a point when at least two shots see it: in the frame, facing the camera at
  most 75 degrees off, a pixel covering at most CORNER_BLOCK texels of the corner's scale, and
  unoccluded (the ray from the camera reaches it first). Its observations are its exact
  projections (distortion included) plus Gaussian pixel noise; its colour is the true albedo.
  The points lie exactly on the truth surfaces (or the ground plane z = 0).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field
from datetime import datetime, timedelta, timezone
from pathlib import Path

import cv2
import numpy as np
import shapely
from scipy.spatial import cKDTree

from snapwright.errors import SnapwrightError
from snapwright.io.mesh import PolygonMesh
from snapwright.io.progress import progress_bar
from snapwright.photo.network import Camera, Network, Shot
from snapwright.synth.buildings import make_building
from snapwright.synth.occluders import Occluder, add_occluders, place_occluders
from snapwright.synth.render import Lighting, Scene, building_scene, irradiance, render, solar_direction
from snapwright.synth.textures import Palette, Texture

EYE_HEIGHT = (1.5, 1.8)
DISTORTION = (-0.05, 0.012, 2e-4, -1.5e-4)   # OPENCV k1 k2 p1 p2
CORNER_SCALES = (0.01, 0.04)  # metres per texel the corner detector runs at (mip levels)
CORNER_BLOCK = 5             # texels: the corner measure's window; a corner is found in a photo
                             # where one pixel covers at most this many texels of its scale
PANE_CORNER_SCALE = 0.2      # metres: the corners of window and door panes, seen at any distance
CORNER_THRESHOLD = 2e-4      # minimum eigenvalue (OpenCV's scale, luminance in [0, 1])
MAX_PHOTOS = 2000
MAX_OCCLUDERS = 30           # a street's worth; fewer fit around a small building (refused then)
BRIGHTEST_ALBEDO = 0.97      # plaster and window frames: the gains keep it below saturation
SUN_ELEVATION = (25.0, 60.0)  # degrees
SUN_OFF_FRONT = 60.0         # degrees: the most the sun's azimuth leaves the front facade's (south)
PHOTO_INTERVAL = 10.0        # seconds between two photos (at most 10 minutes for all of them)


@dataclass(frozen=True)
class PhotoSettings:
    """Settings of a synthetic network; ``check`` refuses impossible ones, naming the option."""

    photos: int = 24
    width: int = 1024
    height: int = 768
    fov: float = 60.0                 # horizontal field of view, degrees
    distortion: bool = True           # OPENCV model with DISTORTION, else PINHOLE
    seed: int = 0
    noise: float = 0.3                # pixel noise of the observations (standard deviation)
    exposure: float = 0.1             # per-photo gain uniform in [1 - exposure, 1 + exposure]
    max_points: int = 5000            # a random subset when more corners are seen twice
    ground_points: bool = True        # corners on the paved ground around the building too
    occluders: int = 0                # trees, cars and street lamps in front of the facades
    sun_shadows: bool = False         # a seeded sun (site and time) and cast shadows
    white_balance: float = 0.0        # per-photo gain of each RGB channel uniform in [1 - w, 1 + w]

    def check(self) -> None:
        if not 2 <= self.photos <= MAX_PHOTOS:
            raise SnapwrightError(f"must be between 2 and {MAX_PHOTOS} (a network needs two photos or more), "
                                  f"got {self.photos}", "--photos")
        for name, value in (("--width", self.width), ("--height", self.height)):
            if not 16 <= value <= 16384:
                raise SnapwrightError(f"must be between 16 and 16384 pixels, got {value}", name)
        if not (np.isfinite(self.fov) and 10 <= self.fov <= 120):
            raise SnapwrightError(f"must be between 10 and 120 degrees, got {self.fov}", "--fov")
        if not (np.isfinite(self.noise) and 0 <= self.noise <= 10):
            raise SnapwrightError(f"must be between 0 and 10 pixels, got {self.noise}", "--pixel-noise")
        if not (np.isfinite(self.exposure) and 0 <= self.exposure < 1):
            raise SnapwrightError(f"must be in [0, 1), got {self.exposure}", "--exposure")
        if not 1 <= self.max_points <= 10_000_000:
            raise SnapwrightError(f"must be between 1 and 10000000, got {self.max_points}", "--max-points")
        if not 0 <= self.occluders <= MAX_OCCLUDERS:
            raise SnapwrightError(f"must be between 0 and {MAX_OCCLUDERS}, got {self.occluders}", "--occluders")
        if not (np.isfinite(self.white_balance) and 0 <= self.white_balance <= 0.5):
            raise SnapwrightError(f"must be in [0, 0.5], got {self.white_balance}", "--white-balance")


@dataclass(frozen=True)
class Sun:
    """Where the sun is for one photo: the unit vector towards it (world: x east, y north, z up),
    the UTC time and the site that give it."""

    direction: np.ndarray
    time: datetime
    latitude: float
    longitude: float

    def as_dict(self) -> dict:
        x, y, z = self.direction
        return {"sun": [round(float(c), 6) for c in self.direction], "timestamp": self.time.isoformat(),
                "latitude": round(self.latitude, 4), "longitude": round(self.longitude, 4),
                "azimuth_degrees": round(float(np.degrees(np.arctan2(x, y)) % 360), 3),
                "elevation_degrees": round(float(np.degrees(np.arcsin(z))), 3)}


@dataclass
class SyntheticNetwork:
    """A network with its truth: the model, the scene it was rendered from, per point its scene
    face and material, per shot its light (exposure included), the occluders; truth queries for
    texturing tests by truth face (:meth:`albedo_at`, :meth:`irradiance_at`, :meth:`unoccluded`)."""

    network: Network
    truth: PolygonMesh
    scene: Scene
    lighting: dict[int, Lighting]
    point_faces: np.ndarray                  # (N,) scene face of every point
    settings: PhotoSettings
    summary: dict = field(default_factory=dict)
    occluders: list[Occluder] = field(default_factory=list)

    @property
    def point_materials(self) -> list[str]:
        return [self.scene.textures[self.scene.texture_of[f]].material for f in self.point_faces]

    def albedo_at(self, points: np.ndarray, truth_faces: np.ndarray, footprint: np.ndarray | float = 0.0
                  ) -> np.ndarray:
        """(N, 3) float32 true albedo in [0, 1] of (N, 3) points on the truth faces (indices into
        ``truth``), filtered to ``footprint`` metres (0: the finest texels; no light)."""
        return self.scene.albedo(points, self.scene.scene_faces(truth_faces), footprint)

    def irradiance_at(self, points: np.ndarray, truth_faces: np.ndarray, shot_id: int) -> np.ndarray:
        """(N,) light on the points in shot ``shot_id``: ambient + sun x max(0, n . s) x visibility
        (0 in a cast shadow); a photo's pixel is albedo x this x the shot's ``lighting[id].gain``."""
        return irradiance(self.scene, points, self.scene.scene_faces(truth_faces), self.lighting[shot_id])

    def unoccluded(self, points: np.ndarray, shot_id: int) -> np.ndarray:
        """(N,) bool: shot ``shot_id``'s centre sees each surface point, nothing (occluder or
        building) in between; whether it is in the frame is not tested."""
        return self.scene.unoccluded(self.network.shots[shot_id].center, points)


def make_camera(settings: PhotoSettings) -> Camera:
    """The one camera of a synthetic network (see the module docstring)."""
    w, h = settings.width, settings.height
    f = (w / 2) / np.tan(np.radians(settings.fov) / 2)
    cx, cy = w / 2 + 0.004 * w, h / 2 - 0.003 * h
    if settings.distortion:
        return Camera(1, "OPENCV", w, h, (f, f, cx, cy, *DISTORTION))
    return Camera(1, "PINHOLE", w, h, (f, f, cx, cy))


def look_at(center: np.ndarray, target: np.ndarray, roll: float = 0.0) -> np.ndarray:
    """World-to-camera rotation of a camera at ``center`` looking at ``target``, x right, y down,
    rolled by ``roll`` radians about its view axis."""
    forward = np.asarray(target, float) - center
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    c, s = np.cos(roll), np.sin(roll)
    right, down = c * right + s * down, -s * right + c * down
    return np.array([right, down, forward])


def _rounded_rectangle(x0, y0, x1, y1, distance, count, start):
    """``count`` (x, y) points evenly along the curve at ``distance`` around the rectangle
    (x0, y0)-(x1, y1), anticlockwise from ``start`` (a fraction of the way round)."""
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    directions = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)]
    lengths = []
    for side in range(4):
        lengths += [x1 - x0 if side % 2 == 0 else y1 - y0, np.pi / 2 * distance]   # a side, then a corner arc
    ends = np.cumsum(lengths)
    out = []
    for s in (start + np.arange(count) / count) % 1.0 * ends[-1]:
        k = min(int(np.searchsorted(ends, s, side="right")), len(lengths) - 1)
        along = s - (ends[k - 1] if k else 0.0)
        side = k // 2
        walk = np.array(directions[side])
        outward = np.array([walk[1], -walk[0]])           # right of the walk: away from the building
        if k % 2 == 0:
            out.append(np.array(corners[side]) + along * walk + distance * outward)
        else:
            angle = along / distance
            corner = np.array(corners[(side + 1) % 4])
            out.append(corner + distance * (np.cos(angle) * outward + np.sin(angle) * walk))
    return np.array(out)


def photographer_shots(truth: PolygonMesh, settings: PhotoSettings, camera: Camera) -> list[Shot]:
    """Shots around ``truth`` as a photographer takes them (see the module docstring)."""
    rng = np.random.default_rng([settings.seed, 7300])
    (x0, y0, _), (x1, y1, top) = truth.bounds
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    half_v = np.arctan((camera.height / 2) / camera.K[1, 1])
    reach = np.tan(half_v + np.radians(16))                     # what the view holds above eye height
    distance = max(6.0, (top - EYE_HEIGHT[0]) / reach * 1.05, 0.5 * max(x1 - x0, y1 - y0))
    count = settings.photos
    high = count // 4 if count >= 4 else 0
    low = count - high
    start = rng.random()
    positions = [(p, "low") for p in _rounded_rectangle(x0, y0, x1, y1, distance, low, start)]
    if high:
        positions += [(p, "high") for p in _rounded_rectangle(x0, y0, x1, y1, 1.25 * distance, high, start + 0.5 / high)]
    shots = []
    for k, (xy, kind) in enumerate(positions):
        xy = xy + rng.normal(0, 0.25, 2)
        nearest = np.clip(xy, [x0, y0], [x1, y1])
        if kind == "low":
            z = rng.uniform(*EYE_HEIGHT)
            aim = 0.55 * nearest + 0.45 * centre
            along = np.linalg.norm(aim - xy)
            pitch = np.clip(np.arctan2(0.5 * top - z, along), 0, np.radians(22))
            target = np.array([*aim, z + along * np.tan(pitch)])
        else:
            z = top + 0.5 * distance + rng.uniform(-0.5, 0.5)
            target = np.array([*centre, 0.4 * top])
        center = np.array([*xy, z])
        R = look_at(center, target + rng.normal(0, 0.04, 3) * np.linalg.norm(target - center),
                    np.radians(rng.normal(0, 1.2)))
        shots.append(Shot(k + 1, f"IMG_{k + 1:04d}.jpg", camera, R, -R @ center))
    return shots


def feature_candidates(scene: Scene, *, threshold: float = CORNER_THRESHOLD, ground: bool = True
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Corners of every texture at each of CORNER_SCALES, coarser ones only where no finer one is
    near, and the corners of window and door panes (see the module docstring): (N, 3) points,
    (N,) scene faces and (N,) scales in metres."""
    found: list[tuple[np.ndarray, np.ndarray, float]] = []
    for texture in scene.textures:
        if scene.labels[texture.faces[0]] == "occluder" or (not ground and scene.truth_face[texture.faces[0]] < 0):
            continue
        levels = sorted({int(np.clip(np.round(np.log2(scale / texture.texel)), 0, len(texture.levels) - 1))
                         for scale in CORNER_SCALES})
        for level in levels:
            uv = _texture_corners(texture, level, threshold)
            if len(uv) == 0:
                continue
            owner = np.full(len(uv), -1)
            for f in texture.faces:
                inside = shapely.contains_xy(shapely.Polygon(texture.uv(scene.rings[f])), uv[:, 0], uv[:, 1])
                owner[inside & (owner < 0)] = f
            keep = owner >= 0
            found.append((texture.point(uv[keep]), owner[keep], texture.texel * 2 ** level))
    for face, label in enumerate(scene.labels):
        if label in ("window", "door"):
            found.append((scene.rings[face], np.full(len(scene.rings[face]), face), PANE_CORNER_SCALE))
    if not found:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros(0)
    points = np.concatenate([p for p, _, _ in found])
    faces = np.concatenate([f for _, f, _ in found])
    scales = np.concatenate([np.full(len(p), s) for p, _, s in found])
    keep = np.ones(len(points), bool)
    for scale in np.unique(scales)[1:]:                   # coarse corners that repeat a finer one go
        finer = scales < scale
        if finer.any():
            near = cKDTree(points[finer]).query(points[scales == scale], distance_upper_bound=1.5 * scale)[0]
            keep[np.flatnonzero(scales == scale)[np.isfinite(near)]] = False
    keep |= np.isin(np.arange(len(points)), np.flatnonzero(scales == PANE_CORNER_SCALE))
    return points[keep], faces[keep], scales[keep]


def _texture_corners(texture: Texture, level: int, threshold: float) -> np.ndarray:
    """(N, 2) plane coordinates of the corners of ``texture``'s mip ``level`` inside its faces."""
    image = texture.levels[level]
    if min(image.shape[:2]) < 3 * CORNER_BLOCK:
        return np.zeros((0, 2))
    gray = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY).astype(np.float32) / 255.0
    response = cv2.cornerMinEigenVal(gray, CORNER_BLOCK, 3)
    peaks = (response >= cv2.dilate(response, np.ones((7, 7), np.uint8))) & (response > threshold)
    mask = texture.mask.astype(np.uint8)
    if level:
        mask = cv2.resize(mask, (image.shape[1], image.shape[0]), interpolation=cv2.INTER_NEAREST)
    mask = cv2.erode(mask, np.ones((5, 5), np.uint8), borderType=cv2.BORDER_CONSTANT, borderValue=0)
    rows, columns = np.nonzero(peaks & mask.astype(bool))
    # texel j of level k is centred at level-0 texel 2^k j (see textures._lookup)
    step = texture.texel * 2 ** level
    return np.column_stack([texture.u0 + columns * step + 0.5 * texture.texel,
                            texture.v0 + rows * step + 0.5 * texture.texel]) if len(rows) else np.zeros((0, 2))


def visible_in(scene: Scene, shot: Shot, points: np.ndarray, faces: np.ndarray, scales: np.ndarray, *,
               margin: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """Which (N, 3) points (on scene ``faces``, corners of (N,) ``scales`` metres) ``shot`` sees as
    features: (N,) bool and their exact (N, 2) pixel projections (see the module docstring)."""
    camera = shot.camera
    to_camera = shot.center - points
    distance = np.linalg.norm(to_camera, axis=1)
    normals = np.asarray(scene.normals)[faces]
    cosine = np.einsum("ij,ij->i", normals, to_camera) / np.maximum(distance, 1e-12)
    footprint = distance / camera.K[0, 0] / np.sqrt(np.maximum(cosine, 1e-3))
    seen = (cosine > np.cos(np.radians(75))) & (footprint <= CORNER_BLOCK * scales)
    seen &= (points - shot.center) @ shot.direction > 0.1
    pixels = np.full((len(points), 2), np.nan)
    pixels[seen] = shot.project(points[seen])[0]
    with np.errstate(invalid="ignore"):
        seen &= (pixels[:, 0] >= margin) & (pixels[:, 0] <= camera.width - margin)
        seen &= (pixels[:, 1] >= margin) & (pixels[:, 1] <= camera.height - margin)
    at = np.flatnonzero(seen)
    seen[at] = scene.unoccluded(shot.center, points[at])
    return seen, pixels


def sparse_points(scene: Scene, shots: list[Shot], settings: PhotoSettings
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[list[tuple[int, float, float]]]]:
    """Points seen by two shots or more: (N, 3) points, (N,) scene faces, (N, 3) uint8 colours and
    per point its noisy (shot id, x, y) observations."""
    rng = np.random.default_rng([settings.seed, 7400])
    candidates, faces, scales = feature_candidates(scene, ground=settings.ground_points)
    if len(candidates) > 20 * settings.max_points:     # far more than can be kept: thin evenly first
        chosen = np.sort(rng.choice(len(candidates), 20 * settings.max_points, replace=False))
        candidates, faces, scales = candidates[chosen], faces[chosen], scales[chosen]
    views = np.zeros((len(shots), len(candidates)), bool)
    projections = np.zeros((len(shots), len(candidates), 2))
    for k, shot in enumerate(shots):
        views[k], projections[k] = visible_in(scene, shot, candidates, faces, scales)
    keep = np.flatnonzero(views.sum(axis=0) >= 2)
    if len(keep) > settings.max_points:
        keep = np.sort(rng.choice(keep, settings.max_points, replace=False))
    points, faces = candidates[keep], faces[keep]
    colors = np.zeros((len(points), 3), np.uint8)
    textures = np.asarray(scene.texture_of)[faces]
    for t in np.unique(textures):
        at = np.flatnonzero(textures == t)
        texture = scene.textures[t]
        colors[at] = np.clip(np.round(texture.sample(texture.uv(points[at])) * 255), 0, 255).astype(np.uint8)
    observations = []
    for index in keep:
        seen = []
        for k in np.flatnonzero(views[:, index]):
            x, y = projections[k, index] + rng.normal(0, settings.noise, 2)
            seen.append((shots[k].id, float(x), float(y)))
        observations.append(seen)
    return points, faces, colors, observations


def seeded_sun(seed: int, count: int) -> list[Sun]:
    """The sun of each of ``count`` photos: a site and a first UTC time drawn from ``seed`` until the
    sun stands SUN_ELEVATION high within SUN_OFF_FRONT of the south (the front facade), then one
    photo every PHOTO_INTERVAL seconds (all of them within ten minutes)."""
    rng = np.random.default_rng([seed, 7700])
    while True:
        latitude, longitude = rng.uniform(35, 55), rng.uniform(-10, 20)
        start = datetime(2026, 1, 1, tzinfo=timezone.utc) + timedelta(days=int(rng.integers(60, 300)),
                                                                       minutes=int(rng.integers(6 * 60, 18 * 60)))
        x, y, z = solar_direction(start, latitude, longitude)
        azimuth, elevation = np.degrees(np.arctan2(x, y)) % 360, np.degrees(np.arcsin(z))
        if SUN_ELEVATION[0] <= elevation <= SUN_ELEVATION[1] and abs(azimuth - 180) <= SUN_OFF_FRONT:
            break
    step = min(PHOTO_INTERVAL, 600.0 / max(count, 1))
    times = [start + timedelta(seconds=round(k * step, 3)) for k in range(count)]
    return [Sun(solar_direction(t, latitude, longitude), t, float(latitude), float(longitude)) for t in times]


def photo_lighting(settings: PhotoSettings, count: int, suns: list[Sun] | None = None) -> list[Lighting]:
    """One light per photo: the default sun (or each photo's of ``suns``, with cast shadows), a seeded
    exposure gain in [1 - e, 1 + e] and white-balance gains in [1 - w, 1 + w] per channel, all
    scaled down together when the brightest photo would saturate BRIGHTEST_ALBEDO on a wall facing
    the sun (never with the defaults: 0.1 under the default sun)."""
    rng = np.random.default_rng([settings.seed, 7500])
    gains = 1 + settings.exposure * rng.uniform(-1, 1, count)
    balance = np.ones((count, 3), np.float32)
    if settings.white_balance:
        balance = (1 + settings.white_balance * np.random.default_rng([settings.seed, 7510]).uniform(-1, 1, (count, 3))
                   ).astype(np.float32)
    lights = [Lighting(exposure=float(g), white_balance=b) for g, b in zip(gains, balance)]
    if suns is not None:
        lights = [Lighting(sun=sun.direction, shadows=True, exposure=light.exposure, white_balance=light.white_balance)
                  for light, sun in zip(lights, suns)]
    # walls are vertical: the most sun they get is cos(elevation)
    peak = max(light.ambient + light.sun_strength * np.hypot(*light.sun[:2]) for light in lights) if lights else 1.0
    brightest = (1 + settings.exposure) * (1 + settings.white_balance) * peak * BRIGHTEST_ALBEDO
    if brightest > 1:
        for light in lights:
            light.exposure /= brightest
    return lights


def synthesize_network(kind: str, settings: PhotoSettings, folder: str | os.PathLike | None = None, *,
                       progress: bool = False, truth: PolygonMesh | None = None) -> SyntheticNetwork:
    """Build building ``kind`` (seed from ``settings``), place its occluders, render its photos and
    make its sparse cloud. With ``folder``: write ``images/IMG_####.jpg``, ``sparse/`` (a COLMAP
    text model) and ``synth.json`` (settings, per photo its light, gains and sun, the occluders,
    counts) there."""
    settings.check()
    truth = truth if truth is not None else make_building(kind, settings.seed)
    camera = make_camera(settings)
    shots = photographer_shots(truth, settings, camera)
    (x0, y0, _), (x1, y1, _) = truth.bounds
    reach = max(max(x0 - c[0], c[0] - x1, y0 - c[1], c[1] - y1) for c in (s.center for s in shots))
    suns = seeded_sun(settings.seed, len(shots)) if settings.sun_shadows else None
    occluders = place_occluders(truth, settings.occluders, np.array([s.center for s in shots]), settings.seed,
                                suns[0].direction if suns else None)
    scene = building_scene(truth, settings.seed, surroundings=reach + 10.0)
    add_occluders(scene, occluders, Palette.from_seed(settings.seed), settings.seed)
    lights = photo_lighting(settings, len(shots), suns)
    points, faces, colors, observations = sparse_points(scene, shots, settings)
    if len(points) == 0:
        raise SnapwrightError("no texture corner is seen by two photos; add photos or raise the resolution",
                              "--photos")
    images = None
    if folder is not None:
        folder = Path(folder)
        images = folder / "images"
        try:
            images.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise SnapwrightError(f"cannot make the folder ({exc.strerror or exc})", folder) from None
        with progress_bar(len(shots), "rendering", enabled=progress, unit="photo") as bar:
            for shot, light in zip(shots, lights):
                shot.image = images / shot.name
                picture = render(scene, shot, light).image
                if not cv2.imwrite(str(shot.image), picture[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, 94]):
                    raise SnapwrightError("cannot write the photo", shot.image)
                bar.update(1)
    network = Network({shot.id: shot for shot in shots}, points, colors, observations,
                      source=os.fspath(folder) if folder is not None else "synthetic")
    materials = [scene.textures[scene.texture_of[f]].material for f in faces]
    summary = {
        "type": kind, "seed": settings.seed, "photos": len(shots), "width": settings.width,
        "height": settings.height, "fov_degrees": settings.fov,
        "camera": {"model": camera.model, "params": [float(p) for p in camera.params]},
        "settings": asdict(settings), "pixel_noise": settings.noise, "points": int(len(points)),
        "observations": int(sum(len(seen) for seen in observations)),
        "points_by_material": {m: materials.count(m) for m in sorted(set(materials))},
        "lighting": {shot.name: {**light.as_dict(), **(suns[k].as_dict() if suns else {})}
                     for k, (shot, light) in enumerate(zip(shots, lights))},
        "occluders": [o.as_dict() for o in occluders],
        "conventions": "COLMAP: x_cam = R X + t, x right, y down, looking along +z, the centre of the "
                       "top-left pixel at (0.5, 0.5); metres; z up; the front facade faces -y",
    }
    result = SyntheticNetwork(network, truth, scene, {shot.id: light for shot, light in zip(shots, lights)},
                              faces, settings, summary, occluders)
    if folder is not None:
        from snapwright.io.networks import write_colmap_text

        write_colmap_text(network, folder / "sparse")
        (folder / "synth.json").write_text(json.dumps(summary, indent=2) + "\n")
    return result
