"""CityJSON 2.0: the building for GIS and city-model tools, with semantic surfaces and georeferencing.

City-model software (cjio, QGIS, 3D viewers of city data) reads buildings as CityJSON: a surface
per polygon with its holes kept (no triangles), a semantic class per surface and the openings
linked to the walls they are set into. So each Snapwright part becomes one surface of one
"Building" City Object in LoD 2.2:

- a "Solid" with one outer shell when the model is closed, else a "MultiSurface"; rings keep the
  parts' orientation (exterior counter-clockwise seen from outside, holes clockwise), which is
  what makes the closed model a valid solid;
- semantics: one semantic object per surface ("values" maps surface i to object i), its class
  from the label, a window's or door's object a child of its wall's, attributes with the
  Snapwright polygon id and label;
- vertices as integers on a grid ("transform"): model coordinates plus ``offset``, a power-of-ten
  step of 1 mm or finer, counted from the minimum corner; the CRS, if given, in the metadata.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.export.scene import Building, Part

SEMANTIC_TYPES = {
    "ground": "GroundSurface", "wall": "WallSurface", "roof": "RoofSurface",
    "window": "Window", "door": "Door",
    # CityJSON has no balcony surface (CityGML models balconies as BuildingInstallation objects);
    # its faces bound the building's outer shell like a wall, so WallSurface, with the
    # Snapwright label kept in the surface's attributes
    "balcony": "WallSurface",
}

# The grid step: about 1e-8 of the model's extent keeps planes flat and areas exact to ~1e-8 while
# the integers stay near 1e8, within the 32 bits some readers store them in; never finer than
# 1e-6, so that the transform (and, with the translate on the grid, every coordinate) is exact in
# 6 decimals: cjio, once imported, makes json print every float of the process with 6 decimals.
RELATIVE_STEP = 1e-8
FINEST_EXPONENT = -6
COARSEST_EXPONENT = -3    # 1 mm for metric models

CRS_FORMS = (re.compile(r"EPSG:(\d+)", re.IGNORECASE),
             re.compile(r"https?://www\.opengis\.net/def/crs/EPSG/0/(\d+)"))


def write_cityjson(building: Building, path: str | os.PathLike, *, crs: str | None = None,
                   offset: Sequence[float] | None = None) -> None:
    """Write ``building`` to ``path`` as CityJSON 2.0 (UTF-8).

    ``crs`` ("EPSG:7415") goes into the metadata; ``offset`` (three numbers) is added to every
    coordinate, so local model coordinates become coordinates in that CRS.
    """
    path = Path(path)
    reference_system = None if crs is None else crs_url(crs)
    coordinates = building.vertices + parse_offset(offset)
    if not building.parts:
        raise SnapwrightError("the model has no polygons to export", path)
    parts, rings, grid, scale, translate = grid_surfaces(building, coordinates)
    document = {
        "type": "CityJSON",
        "version": "2.0",
        "transform": {"scale": [scale] * 3, "translate": translate.tolist()},
        "metadata": metadata(grid * scale + translate, reference_system),
        "CityObjects": {building.name: {"type": "Building",
                                        "geometry": [geometry(building.closed, parts, rings)]}},
        "vertices": grid.tolist(),
    }
    # "replace": a name taken from an undecodable file name keeps its other characters
    text = json.dumps(document, ensure_ascii=False, separators=(",", ":")).encode("utf-8", "replace")
    try:
        path.write_bytes(text)
    except OSError as error:
        raise SnapwrightError(f"cannot write the CityJSON file: {error.strerror or error}", path) from error


def crs_url(crs: str) -> str:
    """The OGC URL CityJSON wants for an EPSG code ("EPSG:7415" or that URL itself)."""
    for form in CRS_FORMS:
        match = form.fullmatch(crs.strip())
        if match:
            return f"https://www.opengis.net/def/crs/EPSG/0/{int(match.group(1))}"
    raise SnapwrightError(f"{crs!r} is not a coordinate reference system; use EPSG:<code>, e.g. EPSG:7415",
                          "--crs")


def parse_offset(offset: Sequence[float] | None) -> np.ndarray:
    """``offset`` as a (3,) array; zeros when there is none."""
    if offset is None:
        return np.zeros(3)
    values = np.asarray(offset, dtype=np.float64).ravel()
    if values.shape != (3,) or not np.isfinite(values).all():
        raise SnapwrightError(f"the offset must be three finite numbers (x y z), got {offset!r}", "--offset")
    return values


def grid_step(extent: float) -> float:
    """The transform's scale: a power of ten near ``RELATIVE_STEP`` x ``extent``, 1 mm or finer."""
    wanted = math.floor(math.log10(extent * RELATIVE_STEP)) if extent > 0 else COARSEST_EXPONENT
    return 10.0 ** min(COARSEST_EXPONENT, max(FINEST_EXPONENT, wanted))


def grid_surfaces(building: Building, coordinates: np.ndarray
                  ) -> tuple[list[Part], list[list[list[int]]], np.ndarray, float, np.ndarray]:
    """The parts that keep an area on the grid, their rings as indices into the grid vertices.

    Returns (parts, rings per part, (N, 3) int grid vertices in order of first use, scale,
    translate). Welded corners closer than a grid step fall into one grid cell, so a ring may
    repeat a vertex in a row or shrink below a triangle: repeats are dropped, then such holes,
    and a part whose exterior shrank is left out (it has no area to write).
    """
    used = np.unique(np.concatenate([ring for part in building.parts for ring in part.rings]))
    scale = grid_step(float(np.ptp(coordinates[used], axis=0).max()))
    # the minimum corner, moved onto the grid so that exports of one place share one grid
    translate = np.round(coordinates[used].min(axis=0) / scale) * scale
    cells = np.round((coordinates - translate) / scale).astype(np.int64)
    _, representative, cell_of = np.unique(cells, axis=0, return_index=True, return_inverse=True)
    cell_of = cell_of.ravel()
    numbering: dict[int, int] = {}       # cell -> index among the written vertices, by first use
    parts, surfaces = [], []
    for part in building.parts:
        exterior, *holes = (distinct_corners(cell_of[ring].tolist()) for ring in part.rings)
        if len(exterior) < 3:
            continue
        rings = [exterior, *(hole for hole in holes if len(hole) >= 3)]
        parts.append(part)
        surfaces.append([[numbering.setdefault(cell, len(numbering)) for cell in ring] for ring in rings])
    return parts, surfaces, cells[representative[list(numbering)]], scale, translate


def distinct_corners(ring: list[int]) -> list[int]:
    """``ring`` without the vertices equal to the one before them (cyclically)."""
    return [vertex for i, vertex in enumerate(ring) if vertex != ring[i - 1]]


def geometry(closed: bool, parts: list[Part], rings: list[list[list[int]]]) -> dict:
    surfaces = semantic_surfaces(parts)
    values = list(range(len(parts)))
    if closed:
        return {"type": "Solid", "lod": "2.2", "boundaries": [rings],
                "semantics": {"surfaces": surfaces, "values": [values]}}
    return {"type": "MultiSurface", "lod": "2.2", "boundaries": rings,
            "semantics": {"surfaces": surfaces, "values": values}}


def semantic_surfaces(parts: list[Part]) -> list[dict]:
    """One semantic object per written part, openings linked to the surface they are set into.

    Reveals (the sides of an opening, ``side_of`` set) stay at the top: in CityGML a Window or
    Door is a filling of its wall and bounds nothing itself, so a WallSurface under one would
    be misread; their opening is kept in the attribute ``snapwright_side_of``.
    """
    index_of = {part.id: index for index, part in enumerate(parts)}
    surfaces = []
    for part in parts:
        surface = {"type": SEMANTIC_TYPES[part.label], "snapwright_id": part.id, "snapwright_label": part.label}
        if part.side_of is not None:
            surface["snapwright_side_of"] = part.side_of
        elif part.parent in index_of:
            surface["parent"] = index_of[part.parent]
        surfaces.append(surface)
    for index, surface in enumerate(surfaces):
        if "parent" in surface:
            surfaces[surface["parent"]].setdefault("children", []).append(index)
    return surfaces


def metadata(points: np.ndarray, reference_system: str | None) -> dict:
    """The extent in real coordinates, and the CRS when there is one."""
    data: dict = {"geographicalExtent": [*points.min(axis=0).tolist(), *points.max(axis=0).tolist()]}
    if reference_system is not None:
        data["referenceSystem"] = reference_system
    return data
