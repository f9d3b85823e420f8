"""LAS and LAZ through laspy with the lazrs backend.

Reading goes chunk by chunk into preallocated arrays (or through a
:class:`VoxelThinner`), so peak memory stays near the size of the result, not
of the file.  Normals and other attributes Snapwright writes travel as LAS
extra bytes; intensity and classification use the standard fields.
"""

from __future__ import annotations

import itertools
import os
from pathlib import Path
from typing import Iterable

import laspy
import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.io.pointcloud import PointCloud, colors_to_uint8
from snapwright.io.progress import progress_bar
from snapwright.io.voxel import VoxelThinner

CHUNK_POINTS = 1_000_000
_STANDARD_KEPT = ("intensity", "classification", "gps_time")
_NORMALS = ("nx", "ny", "nz")


def read_las_cloud(path: str | os.PathLike, *, voxel: float | None = None, progress: bool = False,
                   chunk_points: int = CHUNK_POINTS) -> PointCloud:
    """Read a LAS/LAZ file, optionally keeping one point per ``voxel`` while streaming."""
    path = Path(path)
    if not path.exists():
        raise SnapwrightError("no such file", path)
    try:
        with laspy.open(path) as reader:
            return _read(reader, path, voxel, progress, chunk_points)
    except SnapwrightError:
        raise
    except (laspy.errors.LaspyException, ValueError, OSError, EOFError, RuntimeError) as exc:
        raise SnapwrightError(f"not a readable LAS/LAZ file ({' '.join(str(exc).split())[:160]})", path) from None


def _read(reader: laspy.LasReader, path: Path, voxel: float | None, progress: bool, chunk_points: int) -> PointCloud:
    header = reader.header
    total = int(header.point_count)
    if total == 0:
        raise SnapwrightError("the file holds zero points", path)
    dims = set(header.point_format.dimension_names)
    extra = list(header.point_format.extra_dimension_names)
    has_color = {"red", "green", "blue"} <= dims
    has_normals = all(n in extra for n in _NORMALS)
    kept = [d for d in _STANDARD_KEPT if d in dims] + [d for d in extra if not (has_normals and d in _NORMALS)]
    thinner = VoxelThinner(np.asarray(header.mins), voxel) if voxel else None
    result = None if thinner else _allocate(total, has_normals, has_color, kept, header)
    done = 0
    with progress_bar(total, f"reading {path.name}", enabled=progress, unit="pt", minimum=2_000_000) as bar:
        for chunk in reader.chunk_iterator(chunk_points):
            part = _chunk_cloud(chunk, has_normals, has_color, kept)
            if len(part) == 0:
                break
            if thinner:
                thinner.add(part)
            else:
                end = min(done + len(part), total)
                _store(result, part.subset(slice(0, end - done)), done)
            done += len(part)
            bar.update(len(part))
    if done < total:
        raise SnapwrightError(f"the header declares {total} points but the file holds {done}", path)
    cloud = thinner.result() if thinner else result
    for name in _STANDARD_KEPT:  # every LAS point has these fields; unused ones are noise
        if name in cloud.attributes and not cloud.attributes[name].any():
            del cloud.attributes[name]
    return cloud


def _allocate(n: int, normals: bool, colors: bool, kept: list[str], header: laspy.LasHeader) -> PointCloud:
    dtypes = {d: header.point_format.dimension_by_name(d).dtype for d in kept}
    return PointCloud(np.empty((n, 3)), np.empty((n, 3)) if normals else None,
                      np.empty((n, 3), np.uint8) if colors else None,
                      {d: np.empty(n, dtype=dtypes[d] if dtypes[d] is not None else np.float64) for d in kept})


def _store(target: PointCloud, part: PointCloud, start: int) -> None:
    stop = start + len(part)
    target.points[start:stop] = part.points
    if target.normals is not None:
        target.normals[start:stop] = part.normals
    if target.colors is not None:
        target.colors[start:stop] = part.colors
    for name, values in target.attributes.items():
        values[start:stop] = part.attributes[name]


def _chunk_cloud(chunk, has_normals: bool, has_color: bool, kept: list[str]) -> PointCloud:
    points = np.column_stack([np.asarray(chunk.x), np.asarray(chunk.y), np.asarray(chunk.z)])
    normals = np.column_stack([np.asarray(chunk[n]) for n in _NORMALS]) if has_normals else None
    colors = None
    if has_color:
        colors = colors_to_uint8(np.column_stack([np.asarray(chunk[c]) for c in ("red", "green", "blue")]))
    return PointCloud(points, normals, colors, {d: np.asarray(chunk[d]) for d in kept})


def write_las_cloud(cloud: PointCloud, path: str | os.PathLike) -> None:
    """Write LAS or LAZ (by extension); see :func:`write_las_chunks`."""
    write_las_chunks([cloud], path, cloud.bounds)


def write_las_chunks(chunks: Iterable[PointCloud], path: str | os.PathLike, bounds: np.ndarray) -> None:
    """Write clouds of the same layout one after another into one LAS/LAZ file.

    ``bounds`` (2, 3) must contain every point: it fixes the offset and a scale of
    0.1 mm, or finer where the extent allows, so that coordinates fit in int32.
    """
    path = Path(path)
    chunks = iter(chunks)
    first = next(chunks)
    header = _header(first, np.asarray(bounds, dtype=np.float64))
    try:
        with laspy.open(path, mode="w", header=header) as writer:
            for chunk in itertools.chain([first], chunks):
                writer.write_points(_record(chunk, header))
    except OSError as exc:
        raise SnapwrightError(f"cannot write ({exc.strerror})", path) from None


def _header(cloud: PointCloud, bounds: np.ndarray) -> laspy.LasHeader:
    header = laspy.LasHeader(point_format=7 if cloud.colors is not None else 6, version="1.4")
    lo, hi = bounds
    header.offsets = np.floor(lo)
    extent = float(np.max(hi - np.floor(lo))) or 1.0
    header.scales = np.full(3, min(1e-4, 10 ** np.ceil(np.log10(extent / 2e9))))
    standard = set(header.point_format.dimension_names)
    if cloud.normals is not None:
        for name in _NORMALS:
            header.add_extra_dim(laspy.ExtraBytesParams(name=name, type=np.float32))
    for name, values in cloud.attributes.items():
        if name not in standard:
            header.add_extra_dim(laspy.ExtraBytesParams(name=name, type=_extra_type(values)))
    return header


def _record(cloud: PointCloud, header: laspy.LasHeader) -> laspy.ScaleAwarePointRecord:
    record = laspy.ScaleAwarePointRecord.zeros(len(cloud), header=header)
    record.x, record.y, record.z = cloud.points.T
    if cloud.colors is not None:
        record.red, record.green, record.blue = (cloud.colors.astype(np.uint16) * 257).T
    if cloud.normals is not None:
        for i, name in enumerate(_NORMALS):
            record[name] = cloud.normals[:, i]
    for name, values in cloud.attributes.items():
        record[name] = values
    return record


def _extra_type(values: np.ndarray) -> np.dtype:
    if values.dtype.kind in "iuf" and values.dtype.itemsize <= 8:
        return values.dtype
    return np.dtype(np.float64)
