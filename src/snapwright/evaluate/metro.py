"""Metro-style two-sided surface distance (Cignoni et al. 1998) between polygon models.

Each surface is sampled uniformly by area; every sample's exact distance to the
other surface's triangles is taken (trimesh's closest-point query).  Faces are
triangulated by ear clipping, so concave n-gons are measured as they are.
All distances are reported relative to the reference's bounding-box diagonal.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import trimesh

from snapwright.errors import SnapwrightError
from snapwright.evaluate.watertight import watertightness
from snapwright.geometry import triangulate_mesh
from snapwright.io.mesh import PolygonMesh
from snapwright.io.pointcloud import PointCloud

DEFAULT_SAMPLES = 100_000


@dataclass(frozen=True)
class DistanceStats:
    min: float
    mean: float
    rms: float
    max: float

    @staticmethod
    def of(distances: np.ndarray, scale: float) -> "DistanceStats":
        d = np.asarray(distances, dtype=np.float64) / scale
        return DistanceStats(float(d.min()), float(d.mean()), float(np.sqrt(np.mean(d * d))), float(d.max()))


def _trimesh(mesh: PolygonMesh, name: str) -> tuple[trimesh.Trimesh, np.ndarray]:
    """The mesh as triangles and the face each triangle comes from."""
    triangles, source = triangulate_mesh(mesh)
    if len(triangles) == 0:
        raise SnapwrightError("the model has no face with a non-zero area", name)
    return trimesh.Trimesh(mesh.vertices, triangles, process=False), source


def sample_surface(mesh: PolygonMesh, count: int, seed: int = 0) -> np.ndarray:
    """(count, 3) points uniformly distributed over the area of the mesh's faces."""
    surface, _ = _trimesh(mesh, "model")
    rng = np.random.default_rng(seed)
    areas = surface.area_faces
    chosen = rng.choice(len(areas), size=count, p=areas / areas.sum())
    r1, r2 = rng.random(count), rng.random(count)
    flip = r1 + r2 > 1
    r1[flip], r2[flip] = 1 - r1[flip], 1 - r2[flip]
    a, b, c = (surface.vertices[surface.faces[chosen, k]] for k in range(3))
    return a + r1[:, None] * (b - a) + r2[:, None] * (c - a)


def nearest_faces(points: np.ndarray, mesh: PolygonMesh, chunk: int = 50_000) -> tuple[np.ndarray, np.ndarray]:
    """(N,) exact Euclidean distance of each point to the nearest face of ``mesh``; (N,) that face."""
    surface, source = _trimesh(mesh, "model")
    distance, face = np.empty(len(points)), np.empty(len(points), dtype=np.int64)
    for start in range(0, len(points), chunk):
        part = slice(start, start + chunk)
        _, distance[part], triangle = trimesh.proximity.closest_point(surface, points[part])
        face[part] = source[triangle]
    return distance, face


def point_to_mesh_distances(points: np.ndarray, mesh: PolygonMesh, chunk: int = 50_000) -> np.ndarray:
    """(N,) exact Euclidean distance of each point to the nearest face of ``mesh``."""
    return nearest_faces(points, mesh, chunk)[0]


def mean_by_reference_face(model: PolygonMesh, reference: PolygonMesh, samples: int = DEFAULT_SAMPLES,
                           seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The model-to-reference mean (as in :func:`evaluate_against_reference`) split by the
    reference face nearest each model sample: per reference face, the share of the model's area
    and its part of the mean (relative to the diagonal; the parts add up to the mean)."""
    diagonal = _diagonal(reference)
    distance, face = nearest_faces(sample_surface(model, samples, seed), reference)
    count = len(reference.faces)
    return (np.bincount(face, minlength=count) / samples,
            np.bincount(face, weights=distance, minlength=count) / (samples * diagonal))


def _diagonal(reference: PolygonMesh) -> float:
    if reference.diagonal <= 0:
        raise SnapwrightError("the reference has a zero-size bounding box", "reference")
    return reference.diagonal


def _summary(model: PolygonMesh) -> dict:
    closed = watertightness(model)
    return {"polygons": len(model.faces), "boundary_edges": closed.boundary_edges,
            "nonmanifold_edges": closed.nonmanifold_edges, "t_junctions": closed.t_junctions}


def evaluate_against_reference(model: PolygonMesh, reference: PolygonMesh,
                               samples: int = DEFAULT_SAMPLES, seed: int = 0) -> dict:
    """Model-to-reference and reference-to-model distances relative to the reference diagonal."""
    diagonal = _diagonal(reference)
    forward = point_to_mesh_distances(sample_surface(model, samples, seed), reference)
    backward = point_to_mesh_distances(sample_surface(reference, samples, seed + 1), model)
    return {"model_to_reference": asdict(DistanceStats.of(forward, diagonal)),
            "reference_to_model": asdict(DistanceStats.of(backward, diagonal)),
            "diagonal": diagonal, **_summary(model)}


def evaluate_against_points(model: PolygonMesh, cloud: PointCloud) -> dict:
    """Distance of every cloud point to the model, relative to the cloud's diagonal."""
    diagonal = cloud.diagonal
    if diagonal <= 0:
        raise SnapwrightError("the cloud has a zero-size bounding box", "points")
    distances = point_to_mesh_distances(cloud.points, model)
    return {"points_to_model": asdict(DistanceStats.of(distances, diagonal)), "diagonal": diagonal,
            "points": len(cloud), **_summary(model)}
