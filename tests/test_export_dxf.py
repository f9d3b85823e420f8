"""DXF export: re-read with ezdxf, the parts, their areas, layers and hierarchy come back."""

from __future__ import annotations

import ezdxf
import numpy as np
import pytest
from ezdxf.render import MeshBuilder

from snapwright.errors import SnapwrightError
from snapwright.export.dxf import APPID, write_dxf
from snapwright.labels import LABEL_COLOR, LABELS


def records(path) -> tuple[ezdxf.document.Drawing, list[dict]]:
    """The document and, per POLYFACE, its XDATA as a dict plus its layer and mesh."""
    doc = ezdxf.readfile(path)
    found = []
    for entity in doc.modelspace().query("POLYLINE"):
        values = [tag.value for tag in entity.get_xdata(APPID)]
        record = dict(zip(values[::2], values[1::2]))
        record["layer"] = entity.dxf.layer
        record["mesh"] = MeshBuilder.from_polyface(entity)
        found.append(record)
    return doc, found


def mesh_area(mesh: MeshBuilder) -> float:
    vertices = np.array([tuple(v) for v in mesh.vertices])
    triangles = np.array(mesh.faces)
    assert triangles.shape[1] == 3
    corners = vertices[triangles]
    return float(0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]),
                                      axis=1).sum())


def test_parts_areas_and_hierarchy_come_back(windowed_building, tmp_path):
    path = tmp_path / "house.dxf"
    write_dxf(windowed_building, path)
    doc, found = records(path)

    assert len(found) == len(windowed_building.parts)
    assert sorted(r["id"] for r in found) == sorted(p.id for p in windowed_building.parts)
    for record in found:
        part = windowed_building.part(record["id"])
        assert record["label"] == part.label and record["layer"] == part.label.upper()
        assert record.get("parent") == part.parent and record.get("side_of") == part.side_of

    areas: dict[str, float] = {}
    for record in found:
        areas[record["label"]] = areas.get(record["label"], 0.0) + mesh_area(record["mesh"])
    expected = windowed_building.area_by_label()
    assert set(areas) == set(expected)
    for label, area in expected.items():
        assert areas[label] == pytest.approx(area, rel=1e-6)

    by_id = {r["id"]: r for r in found}
    openings = [r for r in found if r["label"] in ("window", "door")]
    assert len(openings) == 3
    for record in openings:
        assert by_id[record["parent"]]["label"] == "wall"

    for label in LABELS:
        assert doc.layers.get(label.upper()).rgb == LABEL_COLOR[label]
    auditor = doc.audit()
    assert not auditor.has_errors, [str(e) for e in auditor.errors]


def test_inner_diagonals_are_invisible(windowed_building, tmp_path):
    path = tmp_path / "house.dxf"
    write_dxf(windowed_building, path)
    doc = ezdxf.readfile(path)
    visible = 0
    for entity in doc.modelspace().query("POLYLINE"):
        _, faces = entity.indexed_faces()
        visible += sum(face.is_edge_visible(corner) for face in faces for corner in range(len(face)))
    ring_edges = sum(len(ring) for part in windowed_building.parts for ring in part.rings)
    assert visible == ring_edges


def test_unwritable_path_names_it(windowed_building, tmp_path):
    path = tmp_path / "missing" / "house.dxf"
    with pytest.raises(SnapwrightError, match="missing"):
        write_dxf(windowed_building, path)
