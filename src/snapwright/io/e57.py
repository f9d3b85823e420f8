"""E57 through pye57: every scan of the file, moved by its pose, merged into one cloud."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.io.pointcloud import PointCloud, colors_to_uint8
from snapwright.io.progress import progress_bar

try:  # pye57 has no wheel for some platforms; the other formats must still work there
    import pye57
except ImportError:  # pragma: no cover - depends on the platform
    pye57 = None


def _require() -> None:
    if pye57 is None:
        raise SnapwrightError("E57 support needs the pye57 package, which is not installed", "e57")


def read_e57_cloud(path: str | os.PathLike, *, progress: bool = False) -> PointCloud:
    """All scans of an E57 file in one cloud, in the file's global frame."""
    _require()
    path = Path(path)
    if not path.exists():
        raise SnapwrightError("no such file", path)
    try:
        e57 = pye57.E57(str(path), mode="r")
    except Exception as exc:  # libE57Format raises its own exception types
        raise SnapwrightError(f"not a readable E57 file ({' '.join(str(exc).split())[:160]})", path) from None
    try:
        scans = []
        with progress_bar(e57.scan_count, f"reading {path.name}", enabled=progress, unit="scan", minimum=2) as bar:
            for index in range(e57.scan_count):
                scans.append(_read_scan(e57, index, path))
                bar.update(1)
    finally:
        e57.close()
    if not scans:
        raise SnapwrightError("the file holds zero scans", path)
    return PointCloud.concatenate(scans)


def _read_scan(e57, index: int, path: Path) -> PointCloud:
    fields = set(e57.get_header(index).point_fields)
    try:
        data = e57.read_scan(index, colors="colorRed" in fields, intensity="intensity" in fields,
                             transform=True, ignore_missing_fields=True)
    except Exception as exc:
        raise SnapwrightError(f"scan {index} cannot be read ({' '.join(str(exc).split())[:160]})", path) from None
    points = np.column_stack([data["cartesianX"], data["cartesianY"], data["cartesianZ"]])
    colors = None
    if "colorRed" in data:
        colors = colors_to_uint8(np.column_stack([data["colorRed"], data["colorGreen"], data["colorBlue"]]))
    attributes = {"intensity": np.asarray(data["intensity"])} if "intensity" in data else {}
    attributes["scan"] = np.full(len(points), index, dtype=np.uint16)
    return PointCloud(points, None, colors, attributes)


def write_e57_cloud(cloud: PointCloud, path: str | os.PathLike,
                    poses: list[tuple[np.ndarray, np.ndarray]] | None = None) -> None:
    """Write an E57 file, one scan per value of the ``scan`` attribute (or one scan).

    ``poses`` gives each scan's (rotation quaternion w x y z, translation): the
    points are stored in the scan's own frame, as a scanner would write them.
    Normals are not part of E57 and are not written.
    """
    _require()
    path = Path(path)
    scan_ids = cloud.attributes.get("scan", np.zeros(len(cloud), dtype=np.uint16))
    try:
        e57 = pye57.E57(str(path), mode="w")
    except Exception as exc:
        raise SnapwrightError(f"cannot write ({' '.join(str(exc).split())[:160]})", path) from None
    try:
        for number, scan in enumerate(np.unique(scan_ids)):
            part = cloud.subset(scan_ids == scan)
            rotation, translation = poses[number] if poses else (np.array([1.0, 0, 0, 0]), np.zeros(3))
            local = _to_local(part.points, np.asarray(rotation, float), np.asarray(translation, float))
            data = {"cartesianX": local[:, 0], "cartesianY": local[:, 1], "cartesianZ": local[:, 2]}
            if part.colors is not None:
                for i, channel in enumerate(("colorRed", "colorGreen", "colorBlue")):
                    data[channel] = part.colors[:, i].astype(np.uint8)
            if "intensity" in part.attributes:
                data["intensity"] = part.attributes["intensity"].astype(np.float64)
            e57.write_scan_raw(data, name=f"scan {number}", rotation=np.asarray(rotation, float),
                               translation=np.asarray(translation, float))
    finally:
        e57.close()


def _rotation_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _to_local(points: np.ndarray, rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Inverse of the pose global = R @ local + t, row-wise."""
    return (points - translation) @ _rotation_matrix(rotation)
