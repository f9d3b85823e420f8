"""IFC4 export: spatial tree, one element per part, openings, round trip, schema, georeference."""

from __future__ import annotations

import ifcopenshell
import ifcopenshell.geom
import ifcopenshell.util.element
import ifcopenshell.util.placement
import ifcopenshell.validate
import numpy as np
import pytest

from snapwright.errors import SnapwrightError
from snapwright.export import export
from snapwright.export.ifc import write_ifc
from snapwright.export.scene import Building, Part
from snapwright.model.plane import Plane

LABEL_OF_CLASS = {"IfcWall": "wall", "IfcSlab": "ground", "IfcRoof": "roof", "IfcWindow": "window",
                  "IfcDoor": "door"}


def _written(building: Building, path, **options) -> ifcopenshell.file:
    write_ifc(building, path, **options)
    return ifcopenshell.open(str(path))


@pytest.fixture
def house(windowed_building, tmp_path) -> ifcopenshell.file:
    return _written(windowed_building, tmp_path / "house.ifc")


def _polygon_ids(element) -> list[int]:
    return [int(i) for i in ifcopenshell.util.element.get_psets(element)["Snapwright"]["PolygonIds"]]


def _faces(element) -> list[tuple[np.ndarray, list[np.ndarray]]]:
    """Each face of the element's body face set: its outer ring and its holes, as (K, 3) points."""
    (shape,) = element.Representation.Representations
    assert (shape.ContextOfItems.ContextIdentifier, shape.ContextOfItems.ContextType) == ("Body", "Model")
    (face_set,) = shape.Items
    assert face_set.is_a("IfcPolygonalFaceSet")
    points = np.array(face_set.Coordinates.CoordList)
    faces = []
    for face in face_set.Faces:
        holes = face.InnerCoordIndices if face.is_a("IfcIndexedPolygonalFaceWithVoids") else []
        faces.append((points[np.array(face.CoordIndex) - 1], [points[np.array(h) - 1] for h in holes]))
    return faces


def _vector_area(ring: np.ndarray) -> np.ndarray:
    return 0.5 * np.cross(ring, np.roll(ring, -1, axis=0)).sum(axis=0)


def _area(outer: np.ndarray, holes: list[np.ndarray]) -> float:
    return float(np.linalg.norm(_vector_area(outer)) - sum(np.linalg.norm(_vector_area(h)) for h in holes))


def _volume(element) -> float:
    """Signed volume of a closed face set (divergence theorem); positive when faces point out."""
    return sum(float(_vector_area(outer) @ outer[0]) for outer, _ in _faces(element)) / 3.0


def _own_parts(building: Building) -> list[Part]:
    return [p for p in building.parts if p.side_of is None]


def test_spatial_tree_is_one_nested_chain(house):
    project, site, building, storey = (house.by_type(c) for c in
                                       ("IfcProject", "IfcSite", "IfcBuilding", "IfcBuildingStorey"))
    assert len(project) == len(site) == len(building) == len(storey) == 1
    for whole, part in ((project, site), (site, building), (building, storey)):
        assert part[0].Decomposes[0].RelatingObject == whole[0]
    metre = [u for u in project[0].UnitsInContext.Units if u.UnitType == "LENGTHUNIT"]
    assert [(u.Prefix, u.Name) for u in metre] == [(None, "METRE")]
    for element in house.by_type("IfcBuildingElement"):
        assert ifcopenshell.util.element.get_container(element) == storey[0]


def test_one_element_per_part_by_label(house, windowed_building):
    own = [p.label for p in _own_parts(windowed_building)]
    expected = {cls: own.count(label) for cls, label in LABEL_OF_CLASS.items()}
    expected["IfcOpeningElement"] = own.count("window") + own.count("door")
    assert {cls: len(house.by_type(cls)) for cls in expected} == expected
    assert {s.PredefinedType for s in house.by_type("IfcSlab")} == {"BASESLAB"}
    for element in house.by_type("IfcElement"):
        own_id = _polygon_ids(element)[0]
        label = windowed_building.part(own_id).label
        assert element.Name == ("opening" if element.is_a("IfcOpeningElement") else label) + f" {own_id}"


def test_reveals_are_faces_of_the_wall_the_window_sits_in(house, windowed_building):
    for wall in house.by_type("IfcWall"):
        own, *reveals = _polygon_ids(wall)
        for reveal in reveals:
            assert windowed_building.part(windowed_building.part(reveal).side_of).parent == own


def test_windows_and_doors_fill_openings_in_their_wall(house, windowed_building):
    fillings = house.by_type("IfcWindow") + house.by_type("IfcDoor")
    assert fillings
    for filling in fillings:
        pane = windowed_building.part(_polygon_ids(filling)[0])
        (fills,) = filling.FillsVoids
        (voids,) = fills.RelatingOpeningElement.VoidsElements
        assert voids.RelatingBuildingElement.is_a("IfcWall")
        assert _polygon_ids(voids.RelatingBuildingElement)[0] == pane.parent


def test_openings_are_the_recess_behind_the_wall(house, windowed_building):
    for opening in house.by_type("IfcOpeningElement"):
        pane = windowed_building.part(_polygon_ids(opening)[0])
        wall = windowed_building.part(pane.parent)
        depth = float(np.abs(wall.plane.distance(windowed_building.vertices[pane.rings[0]])).mean())
        assert _volume(opening) == pytest.approx(windowed_building.area(pane) * depth, rel=1e-9)


def test_round_trip_keeps_every_polygon_and_the_area_per_label(house, windowed_building):
    ids, areas = [], {}
    for element in house.by_type("IfcElement"):
        if element.is_a("IfcOpeningElement"):
            continue
        faces = _faces(element)
        assert len(faces) == len(_polygon_ids(element))
        ids += _polygon_ids(element)
        label = LABEL_OF_CLASS[element.is_a()]
        areas[label] = areas.get(label, 0.0) + sum(_area(outer, holes) for outer, holes in faces)
    assert sorted(ids) == sorted(p.id for p in windowed_building.parts)
    expected = windowed_building.area_by_label()
    assert areas.keys() == expected.keys()
    for label, area in expected.items():
        assert areas[label] == pytest.approx(area, rel=1e-6), label


def test_geometry_kernel_builds_every_element_and_openings_cut_only_holes(house, windowed_building):
    settings = ifcopenshell.geom.settings()
    for element in house.by_type("IfcElement"):
        shape = ifcopenshell.geom.create_shape(settings, element)
        assert len(shape.geometry.faces) > 0, element.Name
    for wall in house.by_type("IfcWall"):
        geometry = ifcopenshell.geom.create_shape(settings, wall).geometry
        corners = np.array(geometry.verts).reshape(-1, 3)[np.array(geometry.faces).reshape(-1, 3)]
        area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]),
                                    axis=1).sum()
        parts = [windowed_building.part(i) for i in _polygon_ids(wall)]
        assert area == pytest.approx(sum(windowed_building.area(p) for p in parts), rel=1e-6), wall.Name


def test_schema_and_rules_hold(windowed_building, tmp_path):
    path = tmp_path / "georeferenced.ifc"
    write_ifc(windowed_building, path, crs="EPSG:7415", offset=(85000.0, 446000.0, -1.5))
    logger = ifcopenshell.validate.json_logger()
    ifcopenshell.validate.validate(str(path), logger, express_rules=True)
    assert logger.statements == []


def test_crs_and_offset_become_a_map_conversion(windowed_building, tmp_path):
    model = _written(windowed_building, tmp_path / "rd.ifc", crs="EPSG:7415", offset=(85000.0, 446000.0, -1.5))
    (crs,) = model.by_type("IfcProjectedCRS")
    assert crs.Name == "EPSG:7415"
    (conversion,) = model.by_type("IfcMapConversion")
    assert conversion.TargetCRS == crs and conversion.SourceCRS.ContextType == "Model"
    assert (conversion.Eastings, conversion.Northings, conversion.OrthogonalHeight) == (85000.0, 446000.0, -1.5)
    site = model.by_type("IfcSite")[0]
    assert np.allclose(ifcopenshell.util.placement.get_local_placement(site.ObjectPlacement), np.eye(4))


def test_offset_alone_places_the_site(windowed_building, tmp_path):
    model = _written(windowed_building, tmp_path / "shifted.ifc", offset=(10.0, 20.0, 30.0))
    assert not model.by_type("IfcProjectedCRS") and not model.by_type("IfcMapConversion")
    matrix = ifcopenshell.util.placement.get_local_placement(model.by_type("IfcWall")[0].ObjectPlacement)
    assert np.allclose(matrix[:3, 3], [10.0, 20.0, 30.0])


def test_no_crs_no_georeference(house):
    assert not house.by_type("IfcProjectedCRS") and not house.by_type("IfcMapConversion")


@pytest.mark.parametrize("crs", ["7415", "EPSG:", "epsg:7415", "EPSG:74a5", "EPSG:7415 "])
def test_malformed_crs_is_refused(windowed_building, tmp_path, crs):
    path = tmp_path / "bad.ifc"
    with pytest.raises(SnapwrightError, match="--crs"):
        write_ifc(windowed_building, path, crs=crs)
    assert not path.exists()


def test_unwritable_path_is_named(windowed_building, tmp_path):
    path = tmp_path / "missing" / "house.ifc"
    with pytest.raises(SnapwrightError) as caught:
        write_ifc(windowed_building, path)
    assert str(path) in str(caught.value)


def test_export_dispatches_ifc(windowed_building, tmp_path):
    path = tmp_path / "house.IFC"
    export(windowed_building, path, crs="EPSG:28992")
    assert ifcopenshell.open(str(path)).by_type("IfcProjectedCRS")[0].Name == "EPSG:28992"


def test_other_labels_become_proxies(windowed_building, tmp_path):
    back_wall = next(p for p in _own_parts(windowed_building) if p.label == "wall" and not
                     windowed_building.children(p.id))
    back_wall.label = "balcony"
    model = _written(windowed_building, tmp_path / "balcony.ifc")
    (proxy,) = model.by_type("IfcBuildingElementProxy")
    assert (proxy.ObjectType, proxy.PredefinedType, _polygon_ids(proxy)) == ("balcony", "USERDEFINED",
                                                                              [back_wall.id])


def test_flush_window_still_gets_a_solid_opening(tmp_path):
    # a 4 x 3 wall facing -y with a 2 x 1 hole, and a window filling the hole in the wall's plane
    corners = [(0, 0), (4, 0), (4, 3), (0, 3), (1, 1), (3, 1), (3, 2), (1, 2)]
    vertices = np.array([(x, 0.0, z) for x, z in corners])
    facing = Plane(np.array([0.0, -1.0, 0.0]), 0.0)
    wall = Part(0, "wall", None, None, facing, [[0, 1, 2, 3], [7, 6, 5, 4]])
    window = Part(1, "window", 0, None, facing, [[4, 5, 6, 7]])
    model = _written(Building("flush", vertices, [wall, window], False), tmp_path / "flush.ifc")
    (opening,) = model.by_type("IfcOpeningElement")
    assert _volume(opening) > 0
    assert opening.VoidsElements[0].RelatingBuildingElement.Name == "wall 0"
    assert ifcopenshell.geom.create_shape(ifcopenshell.geom.settings(), model.by_type("IfcWall")[0])
