"""PLY: triangles with per-face labels, for tools that only take triangle meshes.

Each triangle carries ``label`` (the code in :data:`snapwright.labels.LABELS`, listed in the
header comments), ``polygon`` (the part's id) and ``parent`` (its parent's id, -1 for none), so
the polygons and the hierarchy can be rebuilt from the file.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import plyfile

from snapwright.errors import SnapwrightError
from snapwright.export.scene import Building
from snapwright.labels import LABEL_CODE, LABELS, UNLABELLED


def write_ply(building: Building, path: str | os.PathLike) -> None:
    path = Path(path)
    vertex = np.empty(len(building.vertices), dtype=[("x", "f8"), ("y", "f8"), ("z", "f8")])
    vertex["x"], vertex["y"], vertex["z"] = building.vertices.T
    triangles, labels, polygons, parents = [], [], [], []
    for part in building.parts:
        triangles.append(part.triangles)
        count = len(part.triangles)
        labels.append(np.full(count, LABEL_CODE.get(part.label, UNLABELLED), dtype=np.uint8))
        polygons.append(np.full(count, part.id, dtype=np.int32))
        parents.append(np.full(count, -1 if part.parent is None else part.parent, dtype=np.int32))
    triangles = np.concatenate(triangles).astype(np.int32)
    face = np.empty(len(triangles), dtype=[("vertex_indices", "O"), ("label", "u1"), ("polygon", "i4"),
                                           ("parent", "i4")])
    face["vertex_indices"] = list(triangles)
    face["label"], face["polygon"], face["parent"] = np.concatenate(labels), np.concatenate(polygons), \
        np.concatenate(parents)
    comments = [f"{building.name}, written by snapwright"] + \
        [f"label {code} {name}" for code, name in enumerate(LABELS)] + [f"label {UNLABELLED} unlabelled"]
    faces = plyfile.PlyElement.describe(face, "face", val_types={"vertex_indices": "i4"},
                                        len_types={"vertex_indices": "u1"})
    data = plyfile.PlyData([plyfile.PlyElement.describe(vertex, "vertex"), faces], text=False, comments=comments)
    try:
        data.write(str(path))
    except OSError as exc:
        raise SnapwrightError(f"cannot write ({exc.strerror})", path) from None
