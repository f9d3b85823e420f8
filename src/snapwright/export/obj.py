"""OBJ + MTL: one named object per polygon, groups along the hierarchy, a material per label.

Vertices are the building's welded ones, so a closed model is closed by index in the file too.
Polygons with holes (OBJ faces cannot hold them) are written as convex pieces over their own
vertices: neighbours see no T-junctions. A part's ``g`` line names the building and every
ancestor, e.g. ``g house wall_2 window_7``: selecting a wall's group in a CAD tool selects what
is set into it as well. A textured part uses its atlas' material (``texture_K``, ``map_Kd`` naming
``NAME_atlasK.png`` written beside the OBJ) and a ``vt`` per face corner; the others keep the
material of their label.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.export.scene import Building, Part
from snapwright.geometry import convex_pieces
from snapwright.labels import LABEL_COLOR
from snapwright.texture.blobs import encode_png


def part_name(part: Part) -> str:
    return f"{part.label or 'part'}_{part.id}"


def hierarchy_path(building: Building, part: Part) -> list[str]:
    """Names from the top of the hierarchy down to ``part``."""
    names = [part_name(part)]
    while part.parent is not None:
        part = building.part(part.parent)
        names.append(part_name(part))
    return names[::-1]


def faces_of(building: Building, part: Part) -> list[np.ndarray]:
    """The part as n-gons over welded vertex ids: its ring, or convex pieces when it has holes."""
    if len(part.rings) == 1:
        return [np.asarray(part.rings[0], dtype=np.int64)]
    ids = np.concatenate([np.asarray(r, dtype=np.int64) for r in part.rings])
    flat = part.plane.to_2d(building.vertices[ids])
    ends = np.cumsum([len(r) for r in part.rings]).tolist()
    return [ids[piece] for piece in convex_pieces(flat, ends)]


def atlas_names(path: Path, count: int) -> list[str]:
    """File names of the atlas images written beside ``path``."""
    return [f"{path.stem}_atlas{k}.png" for k in range(count)]


def write_obj(building: Building, path: str | os.PathLike) -> None:
    path = Path(path)
    library = path.with_suffix(".mtl")
    atlases = building.atlases()
    lines = [f"# {building.name}: {len(building.parts)} polygons, written by snapwright",
             f"mtllib {library.name}"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in building.vertices]
    uvs = 0
    for part in building.parts:
        textured = part.id in building.textures
        material = f"texture_{atlases.placements[part.id].atlas}" if textured else part.label or "part"
        lines += [f"o {part_name(part)}", f"g {building.name} {' '.join(hierarchy_path(building, part))}",
                  f"usemtl {material}"]
        for face in faces_of(building, part):
            if not textured:
                lines.append("f " + " ".join(str(int(i) + 1) for i in face))
                continue
            uv = building.uv(part, face)
            lines += [f"vt {u:.7f} {1 - v:.7f}" for u, v in uv]      # OBJ's v runs up from the bottom row
            lines.append("f " + " ".join(f"{int(i) + 1}/{uvs + k + 1}" for k, i in enumerate(face)))
            uvs += len(face)
    materials = sorted({part.label or "part" for part in building.parts if part.id not in building.textures})
    mtl = ["# materials by semantic label (texture_K: atlas K), written by snapwright"]
    for name in materials:
        r, g, b = (c / 255 for c in LABEL_COLOR.get(name, (200, 200, 200)))
        mtl += [f"newmtl {name}", f"Kd {r:.4f} {g:.4f} {b:.4f}", "Ka 0 0 0", "d 1", ""]
    names = atlas_names(path, len(atlases.images)) if atlases else []
    for k, name in enumerate(names):
        mtl += [f"newmtl texture_{k}", "Kd 1 1 1", "Ka 0 0 0", "d 1", f"map_Kd {name}", ""]
    try:
        path.write_text("\n".join(lines) + "\n")
        library.write_text("\n".join(mtl))
        for name, image in zip(names, atlases.images if atlases else []):
            (path.parent / name).write_bytes(encode_png(image))
    except OSError as exc:
        raise SnapwrightError(f"cannot write ({exc.strerror})", path) from None
