"""PLY clouds and meshes through plyfile: ascii and binary of either byte order.

Vertex properties may come in any order; x/y/z, normals and colours are
recognised under their common names and every other vertex property is kept as
a named attribute.  Mesh faces keep their group names through ``comment group
<index> <name>`` header lines and a per-face ``group`` index property.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import plyfile

from snapwright.errors import SnapwrightError
from snapwright.io.mesh import PolygonMesh
from snapwright.io.pointcloud import PointCloud, colors_to_uint8

_NORMAL_NAMES = (("nx", "ny", "nz"), ("normal_x", "normal_y", "normal_z"))
_COLOR_NAMES = (("red", "green", "blue"), ("r", "g", "b"), ("diffuse_red", "diffuse_green", "diffuse_blue"))


def _open(path: Path) -> plyfile.PlyData:
    try:
        with open(path, "rb") as stream:
            data = plyfile.PlyData.read(stream, mmap=False)
    except FileNotFoundError:
        raise SnapwrightError("no such file", path) from None
    except (plyfile.PlyParseError, plyfile.PlyHeaderParseError, ValueError, EOFError, UnicodeDecodeError) as exc:
        raise SnapwrightError(f"not a readable PLY file ({_short(exc)})", path) from None
    _check_no_trailing_data(path, data)
    if "vertex" not in data:
        raise SnapwrightError("the PLY file has no 'vertex' element", path)
    return data


def _short(exc: Exception) -> str:
    text = " ".join(str(exc).split())
    return text[:160] or type(exc).__name__


def _check_no_trailing_data(path: Path, data: plyfile.PlyData) -> None:
    """A header that declares fewer elements than the file holds is a lying header, not a cloud."""
    if data.text:
        with open(path, "rb") as stream:
            body = stream.read().split(b"end_header", 1)[1]
        lines = [ln for ln in body.splitlines() if ln.strip()]
        declared = sum(el.count for el in data.elements)
        if len(lines) > declared:
            raise SnapwrightError(
                f"the header declares {declared} element rows but the file holds {len(lines)}", path)
        return
    if any(isinstance(p, plyfile.PlyListProperty) for el in data.elements for p in el.properties):
        return  # list rows have variable size; plyfile already failed on a short file
    with open(path, "rb") as stream:
        header_end = stream.read(64 * 1024).find(b"end_header") + len("end_header")
    expected = sum(el.count * np.dtype(el.dtype()).itemsize for el in data.elements)
    actual = os.path.getsize(path) - header_end
    # the header ends with one newline (\n or \r\n) after 'end_header'
    if actual - expected > 2:
        raise SnapwrightError(
            f"the header declares {expected} bytes of data but the file holds {actual}", path)


def _first_present(names: tuple[tuple[str, str, str], ...], fields: set[str]) -> tuple[str, str, str] | None:
    for triple in names:
        if all(n in fields for n in triple):
            return triple
    return None


def read_ply_cloud(path: str | os.PathLike) -> PointCloud:
    """The vertices of a PLY file as a cloud (faces, if any, are ignored)."""
    path = Path(path)
    vertex = _open(path)["vertex"].data
    fields = set(vertex.dtype.names or ())
    if not {"x", "y", "z"} <= fields:
        raise SnapwrightError("the vertex element has no x, y and z properties", path)
    points = np.column_stack([vertex["x"], vertex["y"], vertex["z"]]).astype(np.float64)
    used = {"x", "y", "z"}
    normals = colors = None
    if (names := _first_present(_NORMAL_NAMES, fields)) is not None:
        normals = np.column_stack([vertex[n] for n in names]).astype(np.float64)
        used.update(names)
    if (names := _first_present(_COLOR_NAMES, fields)) is not None:
        colors = colors_to_uint8(np.column_stack([vertex[n] for n in names]))
        used.update(names)
    attributes = {name: np.array(vertex[name]) for name in vertex.dtype.names if name not in used
                  and vertex.dtype[name].shape == () and vertex.dtype[name].kind != "O"}
    return PointCloud(points, normals, colors, attributes)


def ply_has_faces(path: str | os.PathLike) -> bool:
    """Whether a PLY file holds a non-empty face element (read the header only)."""
    with open(path, "rb") as stream:
        header = stream.read(64 * 1024).split(b"end_header", 1)[0].decode("ascii", "replace")
    for line in header.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0] == "element" and parts[1] == "face":
            return parts[2].isdigit() and int(parts[2]) > 0
    return False


def write_ply_cloud(cloud: PointCloud, path: str | os.PathLike, *, binary: bool = True,
                    byte_order: str = "<") -> None:
    """Write a cloud with its normals, colours and attributes (binary little endian by default)."""
    fields = [("x", "f8"), ("y", "f8"), ("z", "f8")]
    columns = list(cloud.points.T)
    if cloud.normals is not None:
        fields += [("nx", "f4"), ("ny", "f4"), ("nz", "f4")]
        columns += list(cloud.normals.T)
    if cloud.colors is not None:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
        columns += list(cloud.colors.T)
    for name, values in cloud.attributes.items():
        kind = values.dtype if values.dtype.kind in "iuf" and values.dtype.itemsize <= 8 else np.float64
        fields.append((name, np.dtype(kind).str.lstrip("<>|=")))
        columns.append(values)
    table = np.empty(len(cloud), dtype=fields)
    for (name, _), column in zip(fields, columns):
        table[name] = column
    element = plyfile.PlyElement.describe(table, "vertex")
    _write(plyfile.PlyData([element], text=not binary, byte_order=byte_order,
                           comments=["written by snapwright"]), path)


def _write(data: plyfile.PlyData, path: str | os.PathLike) -> None:
    try:
        data.write(str(path))
    except OSError as exc:
        raise SnapwrightError(f"cannot write ({exc.strerror})", path) from None


def read_ply_mesh(path: str | os.PathLike) -> PolygonMesh:
    """A PLY mesh: vertices and n-gon faces, with group names where Snapwright wrote them."""
    path = Path(path)
    data = _open(path)
    vertex = data["vertex"].data
    if "face" not in data:
        raise SnapwrightError("the PLY file has no 'face' element", path)
    face = data["face"].data
    index_field = next((n for n in ("vertex_indices", "vertex_index") if n in (face.dtype.names or ())), None)
    if index_field is None:
        raise SnapwrightError("the face element has no vertex_indices list", path)
    names: dict[int, str] = {}
    for comment in data.comments:
        parts = comment.split(maxsplit=2)
        if len(parts) >= 2 and parts[0] == "group" and parts[1].isdigit():
            names[int(parts[1])] = parts[2] if len(parts) == 3 else ""
    groups = [names.get(int(g), str(int(g))) for g in face["group"]] if "group" in face.dtype.names else []
    vertices = np.column_stack([vertex["x"], vertex["y"], vertex["z"]]).astype(np.float64)
    try:
        return PolygonMesh(vertices, [np.asarray(f) for f in face[index_field]], groups)
    except SnapwrightError as exc:
        raise exc.with_source(path) from None


def write_ply_mesh(mesh: PolygonMesh, path: str | os.PathLike, *, binary: bool = True) -> None:
    """Write vertices and n-gon faces; group names go into header comments."""
    group_names = sorted(set(mesh.groups))
    group_index = {name: i for i, name in enumerate(group_names)}
    vertex = np.empty(len(mesh.vertices), dtype=[("x", "f8"), ("y", "f8"), ("z", "f8")])
    vertex["x"], vertex["y"], vertex["z"] = mesh.vertices.T
    longest = max((len(f) for f in mesh.faces), default=3)
    face = np.empty(len(mesh.faces), dtype=[("vertex_indices", "O"), ("group", "u2")])
    face["vertex_indices"] = [np.asarray(f, dtype=np.int32) for f in mesh.faces]
    face["group"] = [group_index[g] for g in mesh.groups]
    elements = [plyfile.PlyElement.describe(vertex, "vertex"),
                plyfile.PlyElement.describe(face, "face", val_types={"vertex_indices": "i4"},
                                            len_types={"vertex_indices": "u1" if longest < 256 else "u4"})]
    comments = ["written by snapwright"] + [f"group {i} {name}" for i, name in enumerate(group_names)]
    _write(plyfile.PlyData(elements, text=not binary, comments=comments), path)
