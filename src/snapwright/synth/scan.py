"""Scan simulation: what a laser scanner would record of a ground-truth model.

Definitions (all randomness from one seed):

* density: expected points per square metre of surface before visibility;
  each triangle gets a Poisson number of uniformly placed points.
* noise: isotropic Gaussian displacement, standard deviation per coordinate
  = ``noise`` x D, where D is the bounding-box diagonal of the truth model.
* holes: ``holes`` balls with radius uniform in [0.03, 0.08] x D centred on
  random scan points; every point inside is removed (occlusions by trees, cars).
* outliers: ``outliers`` x (points kept) extra points uniform in the truth's
  bounding box grown by 0.1 D on every side, labelled 255.
* scanners: ``all`` sees every surface but the ground face; ``street`` puts
  stations 1.7 m high along the street in front of the building (-y side);
  ``ring`` puts 8 such stations around it; ``aerial`` looks from above along a
  nadir and four 20-degree oblique directions, like airborne LiDAR.  A point
  is kept when it faces a station and the ray to it hits nothing else.

Each point carries its true surface normal (unless disabled), a colour by label,
and the attributes ``label`` (index in :data:`snapwright.labels.LABELS`) and
``face`` (index of the truth face it lies on, -1 for outliers).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from snapwright.errors import SnapwrightError
from snapwright.geometry import triangulate_mesh
from snapwright.io.mesh import PolygonMesh
from snapwright.io.pointcloud import PointCloud
from snapwright.labels import LABEL_CODE, LABEL_COLOR, LABELS, UNLABELLED

SCANNER_MODES = ("street", "ring", "aerial", "all")
STATION_HEIGHT = 1.7
MAX_POINTS = 50_000_000


@dataclass(frozen=True)
class ScanSettings:
    density: float = 300.0
    noise: float = 0.0
    holes: int = 0
    outliers: float = 0.0
    scanners: str = "street"
    seed: int = 0
    normals: bool = True

    def check(self) -> None:
        """Refuse settings that make no scan, with the parameter named."""
        if not (np.isfinite(self.density) and 0 < self.density <= 1e5):
            raise SnapwrightError(f"must be in (0, 100000] points per square metre, got {self.density}", "--density")
        if not (np.isfinite(self.noise) and 0 <= self.noise <= 0.1):
            raise SnapwrightError(f"must be in [0, 0.1] (a fraction of the diagonal), got {self.noise}", "--noise")
        if not 0 <= self.holes <= 10_000:
            raise SnapwrightError(f"must be between 0 and 10000, got {self.holes}", "--holes")
        if not (np.isfinite(self.outliers) and 0 <= self.outliers <= 1):
            raise SnapwrightError(f"must be in [0, 1] (a fraction of the points), got {self.outliers}", "--outliers")
        if self.scanners not in SCANNER_MODES:
            raise SnapwrightError(f"must be one of {', '.join(SCANNER_MODES)}, got {self.scanners!r}", "--scanners")


def simulate_scan(truth: PolygonMesh, settings: ScanSettings = ScanSettings()) -> PointCloud:
    """A synthetic scan of ``truth`` as described in the module docstring."""
    settings.check()
    rng = np.random.default_rng(settings.seed)
    diagonal = truth.diagonal
    triangles, source = triangulate_mesh(truth)
    scanned = np.array([truth.groups[f] != "ground" for f in source], dtype=bool)
    triangles, source = triangles[scanned], source[scanned]
    corners = truth.vertices[triangles]
    areas = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    expected = float(areas.sum() * settings.density)
    if expected > MAX_POINTS:
        raise SnapwrightError(f"would make about {expected:.3g} points (limit {MAX_POINTS:.0e}); lower it", "--density")
    counts = rng.poisson(areas * settings.density)
    which = np.repeat(np.arange(len(triangles)), counts)
    r1, r2 = rng.random(len(which)), rng.random(len(which))
    flip = r1 + r2 > 1
    r1[flip], r2[flip] = 1 - r1[flip], 1 - r2[flip]
    a, b, c = corners[which, 0], corners[which, 1], corners[which, 2]
    points = a + r1[:, None] * (b - a) + r2[:, None] * (c - a)
    normals = np.cross(b - a, c - a)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    faces = source[which]

    keep = _visible(points, normals, truth, triangles, settings.scanners, diagonal)
    points, normals, faces = points[keep], normals[keep], faces[keep]
    if settings.noise > 0:
        points = points + rng.normal(0.0, settings.noise * diagonal, points.shape)
    if settings.holes and len(points):
        keep = np.ones(len(points), dtype=bool)
        for centre in points[rng.choice(len(points), settings.holes)]:
            keep &= np.linalg.norm(points - centre, axis=1) > rng.uniform(0.03, 0.08) * diagonal
        points, normals, faces = points[keep], normals[keep], faces[keep]
    labels = np.array([LABEL_CODE.get(truth.groups[f], UNLABELLED) for f in faces], dtype=np.uint8)
    points, normals, faces, labels = _add_outliers(rng, truth, points, normals, faces, labels, settings.outliers)
    palette = np.array([LABEL_COLOR[name] for name in LABELS] + [(90, 140, 70)] * (256 - len(LABELS)), dtype=np.int16)
    colors = np.clip(palette[labels] + rng.integers(-10, 11, (len(labels), 1)), 0, 255).astype(np.uint8)
    return PointCloud(points, normals if settings.normals else None, colors,
                      {"label": labels, "face": faces.astype(np.int32)})


def _add_outliers(rng, truth, points, normals, faces, labels, fraction):
    count = int(round(fraction * len(points)))
    if count == 0:
        return points, normals, faces, labels
    lo, hi = truth.bounds
    grow = 0.1 * truth.diagonal
    extra = rng.uniform(lo - grow, hi + grow, (count, 3))
    random_normals = rng.normal(size=(count, 3))
    random_normals /= np.linalg.norm(random_normals, axis=1, keepdims=True)
    return (np.concatenate([points, extra]), np.concatenate([normals, random_normals]),
            np.concatenate([faces, np.full(count, -1)]), np.concatenate([labels, np.full(count, UNLABELLED, np.uint8)]))


def _stations(truth: PolygonMesh, mode: str) -> np.ndarray:
    (x0, y0, _), (x1, y1, _) = truth.bounds
    if mode == "street":
        distance = max(8.0, 0.6 * (y1 - y0))
        count = max(3, int(np.ceil((x1 - x0 + 10) / 8)) + 1)
        xs = np.linspace(x0 - 5, x1 + 5, count)
        return np.column_stack([xs, np.full(count, y0 - distance), np.full(count, STATION_HEIGHT)])
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    radius = 0.5 * np.hypot(x1 - x0, y1 - y0) + 8.0
    angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    ring = centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])
    return np.column_stack([ring, np.full(8, STATION_HEIGHT)])


def _aerial_directions() -> np.ndarray:
    tilt = np.radians(20)
    azimuths = np.radians([0, 90, 180, 270])
    oblique = np.column_stack([np.sin(tilt) * np.cos(azimuths), np.sin(tilt) * np.sin(azimuths),
                               np.full(4, np.cos(tilt))])
    return np.vstack([[0, 0, 1.0], oblique])


def _visible(points, normals, truth, triangles, mode, diagonal) -> np.ndarray:
    if mode == "all" or len(points) == 0:
        return np.ones(len(points), dtype=bool)
    surface = trimesh.Trimesh(truth.vertices, triangles, process=False)
    rays = surface.ray  # Embree when embreex is installed, trimesh's own tracer otherwise
    seen = np.zeros(len(points), dtype=bool)
    lift = 1e-4 * diagonal
    if mode == "aerial":
        targets = [(direction, None) for direction in _aerial_directions()]
    else:
        targets = [(None, station) for station in _stations(truth, mode)]
    for direction, station in targets:
        todo = np.flatnonzero(~seen)
        rays_to = (station - points[todo]) if station is not None else np.broadcast_to(direction, (len(todo), 3))
        facing = np.einsum("ij,ij->i", rays_to, normals[todo]) > 0
        todo, rays_to = todo[facing], rays_to[facing]
        if len(todo) == 0:
            continue
        unit = rays_to / np.linalg.norm(rays_to, axis=1, keepdims=True)
        blocked = rays.intersects_any(points[todo] + lift * normals[todo], unit)
        seen[todo[~blocked]] = True
    return seen
