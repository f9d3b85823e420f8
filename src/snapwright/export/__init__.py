"""Writing the model for CAD, GIS and BIM tools, by file extension, with labels and hierarchy.

:func:`export` takes a :class:`~snapwright.export.scene.Building` (see :func:`load_building`)
and writes it as OBJ + MTL, PLY, glTF / GLB, CityJSON, IFC4 or DXF.
"""

from __future__ import annotations

import os
from pathlib import Path

from snapwright.errors import SnapwrightError
from snapwright.export.scene import Building, Part, building_of_mesh, building_of_project, load_building

FORMATS = {".obj": "OBJ + MTL", ".ply": "PLY (triangles, per-face labels)", ".gltf": "glTF 2.0",
           ".glb": "glTF 2.0 binary", ".json": "CityJSON 2.0", ".ifc": "IFC4", ".dxf": "DXF"}

__all__ = ["FORMATS", "Building", "Part", "export", "load_building", "building_of_mesh", "building_of_project"]


def export(building: Building, path: str | os.PathLike, *, crs: str | None = None,
           offset: tuple[float, float, float] | None = None) -> None:
    """Write ``building`` to ``path`` in the format its extension names.

    ``crs`` (e.g. "EPSG:7415") and ``offset`` (added to every coordinate) are written where the
    format holds them (CityJSON, IFC).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise SnapwrightError(f"unknown model format {suffix or '(none)'!r}; use one of {' '.join(FORMATS)}", path)
    if suffix == ".obj":
        from snapwright.export.obj import write_obj
        write_obj(building, path)
    elif suffix == ".ply":
        from snapwright.export.ply import write_ply
        write_ply(building, path)
    elif suffix in (".gltf", ".glb"):
        from snapwright.export.gltf import write_gltf
        write_gltf(building, path)
    elif suffix == ".json":
        from snapwright.export.cityjson import write_cityjson
        write_cityjson(building, path, crs=crs, offset=offset)
    elif suffix == ".ifc":
        from snapwright.export.ifc import write_ifc
        write_ifc(building, path, crs=crs, offset=offset)
    else:
        from snapwright.export.dxf import write_dxf
        write_dxf(building, path)
