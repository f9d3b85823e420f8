"""Unfolding models into paper-model pieces: no overlaps, every face once, tabs, SVG and DXF."""

from __future__ import annotations

import re
from xml.etree import ElementTree

import ezdxf
import numpy as np
import pytest
import shapely
from shapely import affinity

from conftest import unit_cube
from snapwright.errors import SnapwrightError
from snapwright.export import building_of_mesh, building_of_project
from snapwright.export.unfold import arrange, unfold, write_pattern
from snapwright.io import PolygonMesh
from snapwright.model import polygons_from_mesh
from snapwright.model.project import Project
from snapwright.synth.buildings import make_building

SVG = "{http://www.w3.org/2000/svg}"


@pytest.fixture
def bare_building(tmp_path):
    """The L-shaped house without openings, closed, as a Building."""
    project = Project.from_polygons(tmp_path / "h.snapwright", polygons_from_mesh(make_building("l-shaped", 0,
                                                                                               details=False)))
    building = building_of_project(project)
    project.close()
    assert building.closed
    return building


def shared_edges(building) -> set[tuple[int, int, int, int]]:
    """(smaller id, larger id, left part, right part) of each edge two parts run along oppositely."""
    owner = {}
    for part in building.parts:
        for ring in part.rings:
            for i, a in enumerate(ring):
                owner[(a, ring[(i + 1) % len(ring)])] = part.id
    return {(a, b, left, owner[(b, a)]) for (a, b), left in owner.items() if a < b and (b, a) in owner}


def key(edge) -> tuple[int, int, int, int]:
    return edge.a, edge.b, edge.left, edge.right


def check_pieces(building, pieces) -> None:
    total = sum(building.area_by_label().values())
    tolerance = 1e-9 * total

    ids = [part_id for piece in pieces for part_id in piece.part_ids]
    assert sorted(ids) == sorted(part.id for part in building.parts)          # every part exactly once

    for piece in pieces:
        for part_id, face in zip(piece.part_ids, piece.faces):
            assert face.is_valid
            assert face.area == pytest.approx(building.area(building.part(part_id)), rel=1e-6)
        for i, first in enumerate(piece.faces):
            for second in piece.faces[i + 1:]:
                assert first.intersection(second).area <= tolerance
        for tab in piece.tabs:
            assert tab.polygon.area > 0
            for other in piece.faces + [t.polygon for t in piece.tabs if t is not tab]:
                assert tab.polygon.intersection(other).area <= tolerance
    assert sum(face.area for piece in pieces for face in piece.faces) == pytest.approx(total, rel=1e-6)

    folds = [key(fold.edge) for piece in pieces for fold in piece.folds]
    cut_sides = [key(cut.edge) for piece in pieces for cut in piece.cuts if cut.edge is not None]
    tabs = [key(tab.edge) for piece in pieces for tab in piece.tabs]
    assert len(folds) == len(set(folds))
    assert set(folds).isdisjoint(cut_sides)
    assert set(folds) | set(cut_sides) == shared_edges(building)
    for edge in set(cut_sides):
        assert cut_sides.count(edge) == 2 and tabs.count(edge) == 1          # two sides, one tab
    assert len(tabs) == len(set(cut_sides))
    for piece in pieces:
        members = set(piece.part_ids)
        assert all(fold.edge.left in members and fold.edge.right in members for fold in piece.folds)


def check_sheet(pieces) -> None:
    """Laid out for writing, no two pieces (with their tabs) overlap or touch."""
    sheet = arrange(pieces, 0.01)
    placed = []
    for index, piece in enumerate(pieces):
        shapes = shapely.union_all(piece.faces + [t.polygon for t in piece.tabs])
        shape = affinity.affine_transform(shapes, [sheet.factor, 0, 0, sheet.factor, *sheet.offsets[index]])
        x0, y0, x1, y1 = shape.bounds
        assert 0 <= x0 and x1 <= sheet.width and -sheet.height <= y0 and y1 <= 0
        placed.append(shape)
    for i, first in enumerate(placed):
        for second in placed[i + 1:]:
            assert first.distance(second) > 1.0                               # millimetres apart


def test_bare_house_unfolds_into_few_pieces(bare_building):
    pieces = unfold(bare_building)
    check_pieces(bare_building, pieces)
    check_sheet(pieces)
    assert len(pieces) <= 2                   # one measured: the whole house in one piece


def test_windowed_house_unfolds_with_openings(windowed_building):
    pieces = unfold(windowed_building)
    check_pieces(windowed_building, pieces)
    check_sheet(pieces)
    # a window fits neither into its wall's hole nor beside it: the house and one piece per opening
    assert len(pieces) <= 5                   # four measured
    walls = [piece for piece in pieces if 2 in piece.part_ids]
    holed = walls[0].faces[walls[0].part_ids.index(2)]
    assert len(holed.interiors) == 3          # the front wall keeps its holes


def test_cube_and_open_box():
    cube = building_of_mesh(unit_cube(), "cube")
    pieces = unfold(cube)
    check_pieces(cube, pieces)
    assert len(pieces) == 1 and len(pieces[0].folds) == 5 and len(pieces[0].tabs) == 7
    assert all(fold.angle == pytest.approx(90.0) for fold in pieces[0].folds)       # convex: mountains

    whole = unit_cube()
    box = building_of_mesh(PolygonMesh(whole.vertices, whole.faces[:1] + whole.faces[2:]), "box")
    pieces = unfold(box)
    check_pieces(box, pieces)
    assert sum(cut.edge is None for cut in pieces[0].cuts) == 4        # the open rim: cut, no tab


def test_svg_pattern(windowed_building, tmp_path):
    pieces = unfold(windowed_building)
    path = tmp_path / "house.svg"
    write_pattern(pieces, path)
    root = ElementTree.parse(path).getroot()
    groups = root.findall(f"{SVG}g")
    assert len(groups) == len(pieces)
    dashed = [e for e in root.iter(f"{SVG}path") if "fold" in e.get("class") and e.get("stroke-dasharray")]
    drawn = sum(len(re.findall("M", e.get("d"))) for e in dashed)
    assert drawn == sum(len(p.folds) + len(p.tabs) for p in pieces)    # folds and tab bases
    assert len(list(root.iter(f"{SVG}polyline"))) == sum(len(p.tabs) for p in pieces)
    texts = [e.text for e in root.iter(f"{SVG}text")]
    assert all(str(part.id) in texts for part in windowed_building.parts)

    # in the written frame, the pieces' bounding boxes lie apart
    boxes = []
    for group in groups:
        numbers = [float(n) for e in group.iter() for n in re.findall(r"-?\d+\.\d+", e.get("d") or
                                                                     e.get("points") or "")]
        xy = np.array(numbers).reshape(-1, 2)
        boxes.append(shapely.box(*xy.min(axis=0), *xy.max(axis=0)))
    for i, first in enumerate(boxes):
        assert all(not first.intersects(second) for second in boxes[i + 1:])


def test_dxf_pattern(bare_building, tmp_path):
    pieces = unfold(bare_building)
    path = tmp_path / "house.dxf"
    write_pattern(pieces, path, scale=0.02)
    doc = ezdxf.readfile(path)
    assert {"CUT", "FOLD", "TAB", "TEXT"} <= {layer.dxf.name for layer in doc.layers}
    space = doc.modelspace()
    tabs = sum(len(p.tabs) for p in pieces)
    assert len(space.query("LINE[layer=='CUT']")) == sum(len(p.cuts) for p in pieces) - tabs
    assert len(space.query("LINE[layer=='FOLD']")) == sum(len(p.folds) for p in pieces) + tabs
    assert len(space.query("LWPOLYLINE[layer=='TAB']")) == tabs
    assert len(space.query("TEXT[layer=='TEXT']")) == len(bare_building.parts) + len(pieces)
    assert not doc.audit().has_errors


def test_bad_pattern_paths(bare_building, tmp_path):
    pieces = unfold(bare_building)
    with pytest.raises(SnapwrightError, match="pdf"):
        write_pattern(pieces, tmp_path / "house.pdf")
    for name in ("house.svg", "house.dxf"):
        with pytest.raises(SnapwrightError, match="missing"):
            write_pattern(pieces, tmp_path / "missing" / name)
    with pytest.raises(SnapwrightError, match="scale"):
        write_pattern(pieces, tmp_path / "house.svg", scale=0)
