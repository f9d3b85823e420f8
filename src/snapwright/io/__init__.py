"""Reading and writing point clouds and polygon meshes, chosen by file extension.

Clouds: ``.ply .xyz .pts .txt .las .laz .e57`` (read and write).
Meshes: ``.obj .ply`` (read and write); a ``.ply`` with faces is a mesh.
Every failure raises :class:`snapwright.errors.SnapwrightError` naming the file.
"""

from __future__ import annotations

import os
from pathlib import Path

from snapwright.errors import SnapwrightError
from snapwright.io.ascii import read_ascii_cloud, write_ascii_cloud
from snapwright.io.e57 import read_e57_cloud, write_e57_cloud
from snapwright.io.las import read_las_cloud, write_las_chunks, write_las_cloud
from snapwright.io.mesh import PolygonMesh, validate_mesh
from snapwright.io.obj import read_obj, write_obj
from snapwright.io.ply import ply_has_faces, read_ply_cloud, read_ply_mesh, write_ply_cloud, write_ply_mesh
from snapwright.io.pointcloud import PointCloud, validate_cloud
from snapwright.io.voxel import VoxelThinner, voxel_thin

CLOUD_EXTENSIONS = (".ply", ".xyz", ".pts", ".txt", ".las", ".laz", ".e57")
MESH_EXTENSIONS = (".obj", ".ply")

__all__ = ["PointCloud", "PolygonMesh", "read_cloud", "write_cloud", "read_mesh", "write_mesh", "read_any",
           "voxel_thin", "VoxelThinner", "write_las_chunks", "CLOUD_EXTENSIONS", "MESH_EXTENSIONS"]


def _extension(path: Path, allowed: tuple[str, ...], what: str) -> str:
    ext = path.suffix.lower()
    if ext not in allowed:
        raise SnapwrightError(f"unknown {what} extension {ext or '(none)'!r}; use one of {' '.join(allowed)}", path)
    return ext


def _existing(path: str | os.PathLike) -> Path:
    path = Path(path)
    if not path.exists():
        raise SnapwrightError("no such file", path)
    if path.is_dir():
        raise SnapwrightError("is a folder, not a file", path)
    return path


def read_cloud(path: str | os.PathLike, *, voxel: float | None = None, progress: bool = False) -> PointCloud:
    """Read any supported cloud; ``voxel`` keeps one point per voxel of that size.

    LAS/LAZ files are streamed chunk by chunk, so with ``voxel`` a file larger
    than memory can be read.  A PLY mesh's vertices are read as a cloud.
    """
    path = Path(path)
    ext = _extension(path, CLOUD_EXTENSIONS + (".obj",), "point-cloud")
    path = _existing(path)
    if ext in (".las", ".laz"):
        return validate_cloud(read_las_cloud(path, voxel=voxel, progress=progress), str(path))
    if ext == ".ply":
        cloud = read_ply_cloud(path)
    elif ext == ".e57":
        cloud = read_e57_cloud(path, progress=progress)
    elif ext == ".obj":
        cloud = PointCloud(read_obj(path).vertices)
    else:
        cloud = read_ascii_cloud(path, progress=progress)
    cloud = validate_cloud(cloud, str(path))
    return voxel_thin(cloud, voxel) if voxel else cloud


def write_cloud(cloud: PointCloud, path: str | os.PathLike) -> None:
    """Write a cloud in the format its extension names."""
    path = Path(path)
    ext = _extension(path, CLOUD_EXTENSIONS, "point-cloud")
    validate_cloud(cloud, "cloud to write")
    if ext == ".ply":
        write_ply_cloud(cloud, path)
    elif ext in (".las", ".laz"):
        write_las_cloud(cloud, path)
    elif ext == ".e57":
        write_e57_cloud(cloud, path)
    else:
        write_ascii_cloud(cloud, path, delimiter="," if ext == ".txt" else " ")


def read_mesh(path: str | os.PathLike) -> PolygonMesh:
    """Read an OBJ or PLY polygon mesh."""
    path = Path(path)
    ext = _extension(path, MESH_EXTENSIONS, "mesh")
    path = _existing(path)
    mesh = read_obj(path) if ext == ".obj" else read_ply_mesh(path)
    return validate_mesh(mesh, str(path))


def write_mesh(mesh: PolygonMesh, path: str | os.PathLike) -> None:
    """Write an OBJ or PLY polygon mesh."""
    path = Path(path)
    ext = _extension(path, MESH_EXTENSIONS, "mesh")
    validate_mesh(mesh, "mesh to write")
    (write_obj if ext == ".obj" else write_ply_mesh)(mesh, path)


def read_any(path: str | os.PathLike, *, progress: bool = False) -> PointCloud | PolygonMesh:
    """A mesh for OBJ files and PLY files with faces, a cloud for everything else."""
    path = Path(path)
    ext = _extension(path, tuple(sorted(set(CLOUD_EXTENSIONS + MESH_EXTENSIONS))), "input")
    path = _existing(path)
    if ext == ".obj" or (ext == ".ply" and ply_has_faces(path)):
        return read_mesh(path)
    return read_cloud(path, progress=progress)
