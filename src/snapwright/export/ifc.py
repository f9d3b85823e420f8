"""IFC4 export: the building as walls, slabs, roofs, windows and doors of one storey.

The file holds IfcProject > IfcSite > IfcBuilding > IfcBuildingStorey (IfcRelAggregates), and
every element is contained in the storey.  Each element's body is an IfcPolygonalFaceSet with one
indexed face per Snapwright polygon (holes as inner loops), so the model's surfaces, openings
included, come through exactly; the face set is open because a polygon is a surface, not a solid.

Which element each part becomes:

- wall: IfcWall, ground: IfcSlab (BASESLAB), roof: IfcRoof, window: IfcWindow, door: IfcDoor;
  any other label (balcony): IfcBuildingElementProxy with the label as its ObjectType, since IFC4
  has no balcony class and the polygon alone does not say which slab or railing it would be.
- reveals (the side faces of a window's recess) are faces of the element the window is set into:
  they are that wall's surface around the opening, and separate elements would count as extra
  walls in every BIM tool's quantities.
- a window or door set into a part sits in an IfcOpeningElement that voids that part's element
  (IfcRelVoidsElement) and that it fills (IfcRelFillsElement); the opening's body is the closed
  prism between the pane and the wall plane, i.e. the recess the reveals line.

Every element carries the property set "Snapwright" whose "PolygonIds" lists the polygon ids of
its faces in face order, the element's own polygon first (an opening: its window's); Name is
"<label> <id>" ("opening <window id>" for an opening).

Coordinates are the building's own.  With ``crs`` the file is georeferenced: IfcProjectedCRS
named by the EPSG code and an IfcMapConversion whose eastings, northings and height are
``offset``.  With only ``offset`` (no CRS to refer it to) the site is placed at ``offset``.  Either
way coordinates stay small, which keeps their precision in viewers that work in single floats.

Entities are created directly rather than through ``ifcopenshell.api``: the few used here are
plain schema entities, while the API's modules get renamed between releases (void became feature).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import ifcopenshell
import ifcopenshell.guid
import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.export.scene import Building, Part
from snapwright.geometry import newell_normal

ELEMENT_CLASS = {"wall": ("IfcWall", None), "ground": ("IfcSlab", "BASESLAB"), "roof": ("IfcRoof", None),
                 "window": ("IfcWindow", "WINDOW"), "door": ("IfcDoor", "DOOR")}
"""IFC class and PredefinedType of each label; other labels become IfcBuildingElementProxy."""

FILLINGS = ("window", "door")
PSET = "Snapwright"
CRS_PATTERN = re.compile(r"EPSG:\d+")
FLUSH_DEPTH = 0.05
"""Depth of the opening of a pane flush with its wall, as a fraction of the pane's size (the
recess is then empty, but an opening needs a volume)."""


@dataclass
class _Scope:
    """What every element refers to: the file, the body context and the storey's placement."""

    model: ifcopenshell.file
    body: ifcopenshell.entity_instance
    storey_placement: ifcopenshell.entity_instance
    origin: ifcopenshell.entity_instance       # the identity placement every product shares


def write_ifc(building: Building, path: str | os.PathLike, *, crs: str | None = None,
              offset: tuple[float, float, float] | None = None) -> None:
    """Write ``building`` to ``path`` as IFC4 (see the module docstring for the mapping)."""
    path = Path(path)
    _check_crs(crs)
    shift = _offset_vector(offset)
    model = ifcopenshell.file(schema="IFC4")
    model.header.file_name.name = path.name
    model.header.file_name.originating_system = "Snapwright"
    scope, storey = _spatial_tree(model, building, crs, shift)
    elements = _elements(scope, building)
    _contain(model, storey, elements)
    _set_openings(scope, building, elements)
    try:
        path.write_text(model.to_string(), encoding="utf-8")
    except OSError as error:
        raise SnapwrightError(f"cannot write the IFC file: {error.strerror or error}", path) from error


def _check_crs(crs: str | None) -> None:
    if crs is not None and not CRS_PATTERN.fullmatch(crs):
        raise SnapwrightError(f"malformed CRS {crs!r}; give it as EPSG:<code>, e.g. EPSG:7415", "--crs")


def _offset_vector(offset: tuple[float, float, float] | None) -> np.ndarray | None:
    if offset is None:
        return None
    try:
        vector = np.asarray(offset, dtype=np.float64)
    except (TypeError, ValueError):
        vector = np.zeros(0)
    if vector.shape != (3,) or not np.isfinite(vector).all():
        raise SnapwrightError(f"the offset must be three finite numbers, not {offset!r}", "--offset")
    return vector


def _guid() -> str:
    return ifcopenshell.guid.new()


def _spatial_tree(model: ifcopenshell.file, building: Building, crs: str | None,
                  shift: np.ndarray | None) -> tuple[_Scope, ifcopenshell.entity_instance]:
    """Project, site, building and storey, aggregated; the scope elements are written in."""
    origin = _axis_placement(model, (0.0, 0.0, 0.0))
    world = model.create_entity("IfcGeometricRepresentationContext", ContextType="Model",
                                CoordinateSpaceDimension=3, Precision=1e-6, WorldCoordinateSystem=origin)
    body = model.create_entity("IfcGeometricRepresentationSubContext", ContextIdentifier="Body",
                               ContextType="Model", ParentContext=world, TargetView="MODEL_VIEW")
    metre, units = _units(model)
    project = model.create_entity("IfcProject", GlobalId=_guid(), Name=building.name,
                                  RepresentationContexts=[world], UnitsInContext=units)
    if crs is not None:
        _georeference(model, world, metre, crs, shift)
    # without a CRS the offset has nowhere to go but the site's placement
    site_origin = origin if crs is not None or shift is None else _axis_placement(model, tuple(shift))
    site_placement = model.create_entity("IfcLocalPlacement", RelativePlacement=site_origin)
    building_placement = model.create_entity("IfcLocalPlacement", PlacementRelTo=site_placement,
                                             RelativePlacement=origin)
    storey_placement = model.create_entity("IfcLocalPlacement", PlacementRelTo=building_placement,
                                           RelativePlacement=origin)
    site = model.create_entity("IfcSite", GlobalId=_guid(), Name="Site", ObjectPlacement=site_placement,
                               CompositionType="ELEMENT")
    house = model.create_entity("IfcBuilding", GlobalId=_guid(), Name=building.name,
                                ObjectPlacement=building_placement, CompositionType="ELEMENT")
    storey = model.create_entity("IfcBuildingStorey", GlobalId=_guid(), Name="Storey",
                                 ObjectPlacement=storey_placement, CompositionType="ELEMENT", Elevation=0.0)
    for whole, part in ((project, site), (site, house), (house, storey)):
        model.create_entity("IfcRelAggregates", GlobalId=_guid(), RelatingObject=whole, RelatedObjects=[part])
    return _Scope(model, body, storey_placement, origin), storey


def _axis_placement(model: ifcopenshell.file, location: tuple[float, ...]) -> ifcopenshell.entity_instance:
    point = model.create_entity("IfcCartesianPoint", Coordinates=[float(c) for c in location])
    return model.create_entity("IfcAxis2Placement3D", Location=point)


def _units(model: ifcopenshell.file) -> tuple[ifcopenshell.entity_instance, ifcopenshell.entity_instance]:
    """The metre and the unit assignment (metre, square and cubic metre, radian)."""
    metre = model.create_entity("IfcSIUnit", UnitType="LENGTHUNIT", Name="METRE")
    others = [model.create_entity("IfcSIUnit", UnitType=kind, Name=name)
              for kind, name in (("AREAUNIT", "SQUARE_METRE"), ("VOLUMEUNIT", "CUBIC_METRE"),
                                 ("PLANEANGLEUNIT", "RADIAN"))]
    return metre, model.create_entity("IfcUnitAssignment", Units=[metre, *others])


def _georeference(model: ifcopenshell.file, world: ifcopenshell.entity_instance,
                  metre: ifcopenshell.entity_instance, crs: str, shift: np.ndarray | None) -> None:
    """The model context mapped into ``crs``: translated by ``shift``, not rotated or scaled."""
    target = model.create_entity("IfcProjectedCRS", Name=crs, MapUnit=metre)
    east, north, height = (0.0, 0.0, 0.0) if shift is None else (float(c) for c in shift)
    model.create_entity("IfcMapConversion", SourceCRS=world, TargetCRS=target, Eastings=east, Northings=north,
                        OrthogonalHeight=height, XAxisAbscissa=1.0, XAxisOrdinate=0.0, Scale=1.0)


def _owners(building: Building) -> dict[int, list[Part]]:
    """Each element-owning part's id -> its parts, itself first, then the reveals it takes in."""
    present = {p.id for p in building.parts}
    groups = {p.id: [p] for p in building.parts if _host_of_reveal(building, p, present) is None}
    for part in building.parts:
        host = _host_of_reveal(building, part, present)
        if host is not None:
            groups[host].append(part)
    return groups


def _host_of_reveal(building: Building, part: Part, present: set[int]) -> int | None:
    """The part a reveal's window is set into, or None when ``part`` is no reveal or has no host."""
    if part.side_of is None or part.side_of not in present:
        return None
    host = building.part(part.side_of).parent
    # a host that is itself a reveal would leave the chain without an element
    if host is None or host not in present or building.part(host).side_of is not None:
        return None
    return host


def _elements(scope: _Scope, building: Building) -> dict[int, ifcopenshell.entity_instance]:
    """One element per owning part, keyed by that part's id."""
    return {owner: _element(scope, building, parts) for owner, parts in _owners(building).items()}


def _element(scope: _Scope, building: Building, parts: list[Part]) -> ifcopenshell.entity_instance:
    own = parts[0]
    ifc_class, predefined = ELEMENT_CLASS.get(own.label, ("IfcBuildingElementProxy", "USERDEFINED"))
    model = scope.model
    placement = model.create_entity("IfcLocalPlacement", PlacementRelTo=scope.storey_placement,
                                    RelativePlacement=scope.origin)
    faces = _face_set(model, building.vertices, [p.rings for p in parts])
    element = model.create_entity(ifc_class, GlobalId=_guid(), Name=f"{own.label} {own.id}",
                                  ObjectPlacement=placement, Representation=_body(scope, faces))
    if predefined is not None:
        element.PredefinedType = predefined
    if ifc_class == "IfcBuildingElementProxy":
        element.ObjectType = own.label      # USERDEFINED requires it, and it keeps the label readable
    _tag(model, element, [p.id for p in parts])
    return element


def _face_set(model: ifcopenshell.file, vertices: np.ndarray, polygons: list[list[list[int]]],
              closed: bool = False) -> ifcopenshell.entity_instance:
    """An IfcPolygonalFaceSet with one face per polygon (a list of rings: exterior, then holes)."""
    used = sorted({v for rings in polygons for ring in rings for v in ring})
    index = {v: i + 1 for i, v in enumerate(used)}            # IFC lists count from 1
    points = model.create_entity("IfcCartesianPointList3D", CoordList=vertices[used].tolist())
    faces = []
    for exterior, *holes in polygons:
        outer = [index[v] for v in exterior]
        if holes:
            faces.append(model.create_entity("IfcIndexedPolygonalFaceWithVoids", CoordIndex=outer,
                                             InnerCoordIndices=[[index[v] for v in h] for h in holes]))
        else:
            faces.append(model.create_entity("IfcIndexedPolygonalFace", CoordIndex=outer))
    return model.create_entity("IfcPolygonalFaceSet", Coordinates=points, Closed=closed, Faces=faces)


def _body(scope: _Scope, item: ifcopenshell.entity_instance) -> ifcopenshell.entity_instance:
    shape = scope.model.create_entity("IfcShapeRepresentation", ContextOfItems=scope.body,
                                      RepresentationIdentifier="Body", RepresentationType="Tessellation",
                                      Items=[item])
    return scope.model.create_entity("IfcProductDefinitionShape", Representations=[shape])


def _tag(model: ifcopenshell.file, element: ifcopenshell.entity_instance, ids: list[int]) -> None:
    """The "Snapwright" property set naming the polygons ``element`` was made from, in face order."""
    values = [model.create_entity("IfcIdentifier", str(i)) for i in ids]
    listed = model.create_entity("IfcPropertyListValue", Name="PolygonIds", ListValues=values)
    pset = model.create_entity("IfcPropertySet", GlobalId=_guid(), Name=PSET, HasProperties=[listed])
    model.create_entity("IfcRelDefinesByProperties", GlobalId=_guid(), RelatedObjects=[element],
                        RelatingPropertyDefinition=pset)


def _contain(model: ifcopenshell.file, storey: ifcopenshell.entity_instance,
             elements: dict[int, ifcopenshell.entity_instance]) -> None:
    if not elements:
        return      # the relation must name at least one element
    model.create_entity("IfcRelContainedInSpatialStructure", GlobalId=_guid(),
                        RelatedElements=list(elements.values()), RelatingStructure=storey)


def _set_openings(scope: _Scope, building: Building, elements: dict[int, ifcopenshell.entity_instance]) -> None:
    """Each window or door set into an element: an opening voiding that element, filled by it."""
    for part in building.parts:
        if part.label in FILLINGS and part.id in elements and part.parent in elements:
            _opening(scope, building, part, building.part(part.parent), elements[part.parent],
                     elements[part.id])


def _opening(scope: _Scope, building: Building, pane: Part, host: Part,
             host_element: ifcopenshell.entity_instance, filling: ifcopenshell.entity_instance) -> None:
    model = scope.model
    vertices, faces = _prism(*_recess(building, pane, host))
    placement = model.create_entity("IfcLocalPlacement", PlacementRelTo=host_element.ObjectPlacement,
                                    RelativePlacement=scope.origin)
    opening = model.create_entity("IfcOpeningElement", GlobalId=_guid(), Name=f"opening {pane.id}",
                                  ObjectPlacement=placement, PredefinedType="OPENING",
                                  Representation=_body(scope, _face_set(model, vertices, faces, closed=True)))
    _tag(model, opening, [pane.id])
    # the filling is placed in its opening, as IFC readers expect of a window or door
    filling.ObjectPlacement.PlacementRelTo = placement
    model.create_entity("IfcRelVoidsElement", GlobalId=_guid(), RelatingBuildingElement=host_element,
                        RelatedOpeningElement=opening)
    model.create_entity("IfcRelFillsElement", GlobalId=_guid(), RelatingOpeningElement=opening,
                        RelatedBuildingElement=filling)


def _recess(building: Building, pane: Part, host: Part) -> tuple[np.ndarray, np.ndarray]:
    """The pane's outline on the host's plane and on the pane, both (K, 3); the second
    counter-clockwise seen from the side away from the first."""
    far = building.vertices[pane.rings[0]]
    normal = host.plane.normal
    heights = host.plane.distance(far)
    near = far - heights[:, None] * normal
    depth = float(heights.mean())
    size = float(np.ptp(far, axis=0).max())
    if abs(depth) <= 1e-6 * size:
        depth = -FLUSH_DEPTH * size        # inwards, where a recess would be
        far = near + depth * normal
    if newell_normal(far) @ (np.sign(depth) * normal) < 0:
        near, far = near[::-1], far[::-1]
    return near, far


def _prism(near: np.ndarray, far: np.ndarray) -> tuple[np.ndarray, list[list[list[int]]]]:
    """The closed prism between two outlines from :func:`_recess`, faces pointing outwards: its
    vertices (near, then far) and its faces as polygons of one ring each."""
    count = len(near)
    caps = [list(range(count - 1, -1, -1)), list(range(count, 2 * count))]
    sides = [[i, (i + 1) % count, count + (i + 1) % count, count + i] for i in range(count)]
    return np.concatenate([near, far]), [[ring] for ring in caps + sides]
