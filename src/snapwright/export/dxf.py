"""The model as DXF (R2010) for CAD tools: one layer per semantic class, one POLYFACE per part.

Each part is one POLYFACE mesh on its label's layer (``WALL``, ``ROOF``, ...; the label colour as
the layer's true colour), with the part's triangles as faces. A POLYFACE rather than one 3DFACE per
triangle keeps one entity per polygon, so a reader counts polygons by counting entities and finds
the ids once per part; the triangulation's inner diagonals are marked invisible, so CAD tools draw
the polygon's outline (holes included) rather than its triangles.

Ids and hierarchy travel as XDATA of the application ``SNAPWRIGHT`` on each POLYFACE, as
key / value pairs: ``(1000, "id"), (1071, id)``, ``(1000, "label"), (1000, label)`` and, where
set, ``(1000, "parent"), (1071, parent id)`` and ``(1000, "side_of"), (1071, part id)``.
"""

from __future__ import annotations

import os

import ezdxf
from ezdxf.document import Drawing
from ezdxf.entities import Polyface

from snapwright.errors import SnapwrightError
from snapwright.export.scene import Building, Part
from snapwright.labels import LABEL_COLOR, LABELS

APPID = "SNAPWRIGHT"
METRES = 6          # $INSUNITS code


def layer_name(label: str) -> str:
    return label.upper()


def write_dxf(building: Building, path: str | os.PathLike) -> None:
    """Write ``building`` to ``path`` as DXF R2010; SnapwrightError naming the path if it cannot."""
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = METRES
    doc.appids.add(APPID)
    for label in dict.fromkeys([*LABELS, *(part.label for part in building.parts)]):
        layer = doc.layers.add(layer_name(label))
        if label in LABEL_COLOR:
            layer.rgb = LABEL_COLOR[label]
    for part in building.parts:
        _add_part(doc, building, part)
    try:
        doc.saveas(path)
    except OSError as error:
        raise SnapwrightError(f"cannot write DXF: {error.strerror or error}", path) from error


def _add_part(doc: Drawing, building: Building, part: Part) -> Polyface:
    mesh = doc.modelspace().add_polyface(dxfattribs={"layer": layer_name(part.label)})
    mesh.append_faces([building.vertices[triangle].tolist() for triangle in part.triangles])
    _hide_inner_edges(mesh, part)
    mesh.set_xdata(APPID, _xdata(part))
    return mesh


def _hide_inner_edges(mesh: Polyface, part: Part) -> None:
    """Mark triangle edges that are no ring edge invisible (a negative index in the face record)."""
    outline = {(ring[i], ring[(i + 1) % len(ring)]) for ring in part.rings for i in range(len(ring))}
    _, records = mesh.indexed_faces()
    for triangle, record in zip(part.triangles.tolist(), records):
        for corner in range(3):
            if (triangle[corner], triangle[(corner + 1) % 3]) not in outline:
                name = f"vtx{corner}"
                record.face_record.dxf.set(name, -abs(record.face_record.dxf.get(name)))


def _xdata(part: Part) -> list[tuple[int, int | str]]:
    tags: list[tuple[int, int | str]] = [(1000, "id"), (1071, part.id), (1000, "label"), (1000, part.label)]
    for key, value in (("parent", part.parent), ("side_of", part.side_of)):
        if value is not None:
            tags += [(1000, key), (1071, value)]
    return tags
