"""Wavefront OBJ polygon meshes: n-gon faces with their ``o`` object and ``g`` group names.

Texture and normal indices (``f 1/2/3``) and relative indices (``f -1 -2 -3``)
are read; texture coordinates, normals, lines and materials are not kept.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.io.mesh import PolygonMesh

_IGNORED = {"vt", "vn", "vp", "l", "p", "s", "usemtl", "mtllib", "cstype", "deg", "curv", "surf", "parm",
            "end", "mg", "lod", "shadow_obj", "trace_obj"}


def read_obj(path: str | os.PathLike) -> PolygonMesh:
    """Read an OBJ file into a :class:`PolygonMesh`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except FileNotFoundError:
        raise SnapwrightError("no such file", path) from None
    except UnicodeDecodeError:
        raise SnapwrightError("not a text file (it holds bytes that are not UTF-8 text)", path) from None
    vertices: list[list[float]] = []
    faces: list[list[int]] = []
    groups: list[str] = []
    objects: list[str] = []
    group = obj = ""
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        key, _, rest = line.partition(" ")
        if key == "v":
            values = rest.split()
            if len(values) < 3:
                raise SnapwrightError(f"line {number}: a vertex needs x y z", path)
            try:
                vertices.append([float(v) for v in values[:3]])
            except ValueError:
                raise SnapwrightError(f"line {number}: vertex coordinates are not numbers", path) from None
        elif key == "f":
            faces.append(_face(rest.split(), len(vertices), number, path))
            groups.append(group)
            objects.append(obj)
        elif key == "g":
            group = rest.strip()
        elif key == "o":
            obj = rest.strip()
        elif key not in _IGNORED:
            raise SnapwrightError(f"line {number}: unknown OBJ statement {key!r}", path)
    return PolygonMesh(np.array(vertices, dtype=np.float64).reshape(-1, 3), faces, groups, objects)


def _face(tokens: list[str], vertex_count: int, number: int, path: Path) -> list[int]:
    if len(tokens) < 3:
        raise SnapwrightError(f"line {number}: a face needs at least 3 vertices", path)
    face = []
    for token in tokens:
        try:
            index = int(token.split("/", 1)[0])
        except ValueError:
            raise SnapwrightError(f"line {number}: face index {token!r} is not a number", path) from None
        index = index - 1 if index > 0 else vertex_count + index
        if not 0 <= index < vertex_count:
            raise SnapwrightError(f"line {number}: face refers to vertex {token} which is not defined", path)
        face.append(index)
    return face


def write_obj(mesh: PolygonMesh, path: str | os.PathLike) -> None:
    """Write vertices, then faces under ``o``/``g`` statements whenever the names change."""
    lines = ["# written by snapwright"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in mesh.vertices]
    current_object, current_group = "", ""
    for face, group, obj in zip(mesh.faces, mesh.groups, mesh.objects):
        if obj != current_object:
            lines.append(f"o {obj}".rstrip())
            current_object = obj
        if group != current_group:
            lines.append(f"g {group}".rstrip())
            current_group = group
        lines.append("f " + " ".join(str(i + 1) for i in face))
    try:
        Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")
    except OSError as exc:
        raise SnapwrightError(f"cannot write ({exc.strerror})", path) from None
