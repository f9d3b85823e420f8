"""Helpers the network readers share: numbers parsed with the file and line in the message,
rotations as quaternions, image folders found next to a model."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from snapwright.errors import SnapwrightError

IMAGE_EXTENSIONS = (".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp")


def where(path: str | os.PathLike, line: int | None = None) -> str:
    """``path`` or ``path:line`` for messages (lines counted from 1)."""
    return f"{os.fspath(path)}:{line}" if line is not None else os.fspath(path)


def floats(fields: list[str], path, line: int | None, what: str) -> list[float]:
    """Finite floats of ``fields``, else a SnapwrightError naming the file, line and value."""
    values = []
    for field in fields:
        try:
            value = float(field)
        except ValueError:
            raise SnapwrightError(f"{what}: {field!r} is not a number", where(path, line)) from None
        if not math.isfinite(value):
            raise SnapwrightError(f"{what}: {field!r} is not a finite number", where(path, line))
        values.append(value)
    return values


def ints(fields: list[str], path, line: int | None, what: str) -> list[int]:
    """Integers of ``fields``, else a SnapwrightError naming the file, line and value."""
    values = []
    for field in fields:
        try:
            values.append(int(field))
        except ValueError:
            raise SnapwrightError(f"{what}: {field!r} is not an integer", where(path, line)) from None
    return values


def need(fields: list, count: int, path, line: int | None, what: str, *, exact: bool = False) -> None:
    """A truncated (or, with ``exact``, overlong) record is an error naming what it should hold."""
    if len(fields) < count or (exact and len(fields) != count):
        raise SnapwrightError(f"{what}: expected {count} values, found {len(fields)}"
                              + (" (truncated line?)" if len(fields) < count else ""), where(path, line))


def quaternion_to_matrix(qw: float, qx: float, qy: float, qz: float, source: str) -> np.ndarray:
    """The rotation of a Hamilton quaternion (w first, as COLMAP writes it), normalised."""
    norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    if not norm > 1e-12:
        raise SnapwrightError("the rotation quaternion is zero", source)
    return Rotation.from_quat([qx / norm, qy / norm, qz / norm, qw / norm]).as_matrix()


def matrix_to_quaternion(R: np.ndarray) -> np.ndarray:
    """(qw, qx, qy, qz) of a rotation matrix, with qw >= 0."""
    x, y, z, w = Rotation.from_matrix(np.asarray(R, dtype=np.float64)).as_quat()
    q = np.array([w, x, y, z])
    return -q if q[0] < 0 else q


def nearest_rotation(M: np.ndarray) -> np.ndarray:
    """The rotation closest to a 3 x 3 matrix (SVD), for rotations written with few digits."""
    U, _, Vt = np.linalg.svd(M)
    R = U @ Vt
    if np.linalg.det(R) < 0:
        U[:, -1] *= -1
        R = U @ Vt
    return R


def checked_rotation(M: np.ndarray, source: str, *, tolerance: float = 1e-3) -> np.ndarray:
    """``M`` snapped to the nearest rotation; an error when it is not close to one (or a mirror)."""
    M = np.asarray(M, dtype=np.float64).reshape(3, 3)
    if not np.all(np.isfinite(M)):
        raise SnapwrightError("the rotation has non-finite entries", source)
    if np.abs(M @ M.T - np.eye(3)).max() > tolerance or np.linalg.det(M) < 0:
        raise SnapwrightError("the rotation is not a rotation matrix (not orthonormal, or a mirror)", source)
    return nearest_rotation(M)


def image_folder(*candidates: Path) -> Path | None:
    """The first existing folder of ``candidates``."""
    for folder in candidates:
        if folder is not None and folder.is_dir():
            return folder
    return None


def image_path(folder: Path | None, name: str) -> Path | None:
    """``folder / name`` when that file exists (nothing is read), else None."""
    if folder is None:
        return None
    path = folder / name
    return path if path.is_file() else None


def read_lines(path: Path) -> list[str]:
    """The lines of a text file; missing or unreadable files become SnapwrightErrors."""
    if not path.is_file():
        raise SnapwrightError("no such file", path)
    try:
        return path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise SnapwrightError(f"cannot read ({exc.strerror or exc})", path) from None
