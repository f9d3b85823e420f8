"""Column text clouds: XYZ, PTS and TXT.

Columns are separated by whitespace or commas.  An optional first line of
column names (``x y z nx ny nz red green blue intensity ...``) says what each
column holds; a PTS file may start with its point count instead.  Without
names the column count decides:

====  ===============================================================
 3    x y z
 4    x y z intensity
 6    x y z r g b  when columns 4-6 are integers in 0..255, else x y z nx ny nz
 7    x y z intensity r g b   (the PTS convention)
 9    x y z r g b nx ny nz    or x y z nx ny nz r g b (by the same integer test)
 10   x y z intensity r g b nx ny nz
====  ===============================================================

Any other count keeps columns beyond x y z as attributes ``col3``, ``col4``, ...
"""

from __future__ import annotations

import io
import itertools
import os
from pathlib import Path

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.io.pointcloud import PointCloud, colors_to_uint8
from snapwright.io.progress import progress_bar

_ALIASES = {"r": "red", "g": "green", "b": "blue", "normal_x": "nx", "normal_y": "ny", "normal_z": "nz",
            "i": "intensity", "//x": "x"}
_CHUNK_LINES = 1_000_000


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _split(line: str, delimiter: str | None) -> list[str]:
    return [t for t in (line.split(delimiter) if delimiter else line.split()) if t.strip()]


def read_ascii_cloud(path: str | os.PathLike, *, progress: bool = False) -> PointCloud:
    """Read an XYZ / PTS / TXT file (see the module docstring for the column rules)."""
    path = Path(path)
    try:
        stream = open(path, "r", encoding="utf-8", errors="strict")
    except FileNotFoundError:
        raise SnapwrightError("no such file", path) from None
    with stream:
        try:
            table, names, declared = _read_table(stream, path, progress)
        except UnicodeDecodeError:
            raise SnapwrightError("not a text file (it holds bytes that are not UTF-8 text)", path) from None
    if declared is not None and declared != len(table):
        raise SnapwrightError(f"the first line declares {declared} points but the file holds {len(table)}", path)
    return _cloud_from_columns(table, names, path)


def _read_table(stream: io.TextIOBase, path: Path, progress: bool) -> tuple[np.ndarray, list[str] | None, int | None]:
    first = stream.readline()
    while first and not first.strip():
        first = stream.readline()
    if not first:
        raise SnapwrightError("the file holds zero points", path)
    delimiter = "," if "," in first else None
    tokens = _split(first.strip(), delimiter)
    names = declared = None
    pending: list[str] = []
    if len(tokens) == 1 and tokens[0].isdigit():
        declared = int(tokens[0])                      # PTS: point count on the first line
        first = stream.readline()
        delimiter = "," if "," in first else None
        tokens = _split(first.strip(), delimiter)
    if tokens and not all(_is_number(t) for t in tokens):
        names = [_ALIASES.get(t.lower(), t.lower()) for t in tokens]
    else:
        pending.append(first)
    total = os.fstat(stream.fileno()).st_size
    chunks = []
    with progress_bar(total, f"reading {path.name}", enabled=progress, unit="B", minimum=32e6) as bar:
        while True:
            lines = pending + list(itertools.islice(stream, _CHUNK_LINES))
            pending = []
            lines = [ln for ln in lines if ln.strip()]
            if not lines:
                break
            chunks.append(_parse_lines(lines, delimiter, path, sum(len(c) for c in chunks)))
            bar.update(sum(len(ln) for ln in lines))
    if not chunks:
        raise SnapwrightError("the file holds zero points", path)
    widths = {c.shape[1] for c in chunks}
    if len(widths) > 1:
        raise SnapwrightError(f"rows have different numbers of columns ({sorted(widths)})", path)
    table = np.concatenate(chunks)
    if names is not None and len(names) != table.shape[1]:
        raise SnapwrightError(f"the header names {len(names)} columns but rows have {table.shape[1]}", path)
    return table, names, declared


def _parse_lines(lines: list[str], delimiter: str | None, path: Path, offset: int) -> np.ndarray:
    try:
        table = np.loadtxt(lines, delimiter=delimiter, dtype=np.float64, ndmin=2, comments="#")
    except ValueError as exc:
        raise SnapwrightError(f"malformed row near point {offset}: {' '.join(str(exc).split())[:120]}", path) from None
    if table.shape[1] < 3:
        raise SnapwrightError(f"rows need at least 3 columns (x y z), found {table.shape[1]}", path)
    return table


def _looks_like_rgb(columns: np.ndarray) -> bool:
    return bool(np.all(columns == np.round(columns)) and columns.min() >= 0 and columns.max() <= 255)


def _default_names(table: np.ndarray) -> list[str]:
    width = table.shape[1]
    xyz, rgb, nrm = ["x", "y", "z"], ["red", "green", "blue"], ["nx", "ny", "nz"]
    if width == 3:
        return xyz
    if width == 4:
        return xyz + ["intensity"]
    if width == 6:
        return xyz + (rgb if _looks_like_rgb(table[:, 3:6]) else nrm)
    if width == 7:
        return xyz + ["intensity"] + rgb
    if width == 9:
        return xyz + (rgb + nrm if _looks_like_rgb(table[:, 3:6]) else nrm + rgb)
    if width == 10:
        return xyz + ["intensity"] + rgb + nrm
    return xyz + [f"col{i}" for i in range(3, width)]


def _cloud_from_columns(table: np.ndarray, names: list[str] | None, path: Path) -> PointCloud:
    names = names or _default_names(table)
    column = {name: table[:, i] for i, name in enumerate(names)}
    if not {"x", "y", "z"} <= column.keys():
        raise SnapwrightError(f"the header names no x, y and z columns ({' '.join(names)})", path)
    points = np.column_stack([column.pop(k) for k in ("x", "y", "z")])
    normals = colors = None
    if {"nx", "ny", "nz"} <= column.keys():
        normals = np.column_stack([column.pop(k) for k in ("nx", "ny", "nz")])
    if {"red", "green", "blue"} <= column.keys():
        rgb = np.column_stack([column.pop(k) for k in ("red", "green", "blue")])
        colors = colors_to_uint8(rgb.astype(np.int64) if _looks_like_rgb(rgb) else rgb)
    return PointCloud(points, normals, colors, column)


def write_ascii_cloud(cloud: PointCloud, path: str | os.PathLike, *, delimiter: str = " ") -> None:
    """Write a text cloud with a header line naming the columns (PTS: count line first)."""
    path = Path(path)
    # micrometres whatever the magnitude: georeferenced coordinates keep their precision
    names, columns, formats = ["x", "y", "z"], [cloud.points], ["%.6f"] * 3
    if cloud.normals is not None:
        names += ["nx", "ny", "nz"]
        columns.append(cloud.normals)
        formats += ["%.7g"] * 3
    if cloud.colors is not None:
        names += ["red", "green", "blue"]
        columns.append(cloud.colors.astype(np.float64))
        formats += ["%d"] * 3
    for name, values in cloud.attributes.items():
        names.append(name)
        columns.append(values.astype(np.float64)[:, None])
        formats.append("%d" if values.dtype.kind in "iub" else "%.9g")
    header = delimiter.join(names)
    if path.suffix.lower() == ".pts":
        header = f"{len(cloud)}\n{header}"
    try:
        np.savetxt(path, np.column_stack(columns), fmt=formats, delimiter=delimiter, header=header, comments="")
    except OSError as exc:
        raise SnapwrightError(f"cannot write ({exc.strerror})", path) from None
