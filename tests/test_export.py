"""Export: automatic labels, and OBJ + MTL / PLY / glTF read back with the same polygons, areas
per label and hierarchy (CityJSON, IFC, DXF and unfolding have files of their own)."""

from __future__ import annotations

import numpy as np
import plyfile
import pygltflib
import pytest
import trimesh

from snapwright.errors import SnapwrightError
from snapwright.export import building_of_mesh, export, load_building
from snapwright.geometry import edge_use_counts
from snapwright.io import read_obj
from snapwright.labels import LABELS
from snapwright.synth import make_building
from tests.command_line import gltf_validation


def polygon_area(points: np.ndarray) -> float:
    """Area of a planar 3D polygon (Newell)."""
    total = np.zeros(3)
    for a, b in zip(points, np.roll(points, -1, axis=0)):
        total += np.cross(a, b)
    return float(np.linalg.norm(total) / 2)


def relative_gap(a: dict, b: dict) -> float:
    assert set(a) == set(b), (a, b)
    return max(abs(a[k] - b[k]) / b[k] for k in b)


def test_automatic_labels(windowed_building):
    labels = {p.id: p.label for p in windowed_building.parts}
    counts = {name: sum(1 for v in labels.values() if v == name) for name in set(labels.values())}
    assert counts == {"wall": 16, "roof": 2, "ground": 1, "window": 2, "door": 1}
    door = next(p for p in windowed_building.parts if p.label == "door")
    assert windowed_building.part(door.parent).label == "wall"
    # reveals take the label of the wall their opening is set into
    assert {p.label for p in windowed_building.parts if p.side_of is not None} == {"wall"}


def test_labels_of_a_model_file_without_them(tmp_path):
    truth = make_building("hip", 0, details=False)
    truth.groups = [""] * len(truth.faces)
    building = building_of_mesh(truth, "hip")
    by_normal = {p.id: ("ground" if p.plane.normal[2] < -0.9 else "roof" if p.plane.normal[2] > 0.3 else "wall")
                 for p in building.parts}
    assert {p.id: p.label for p in building.parts} == by_normal and building.closed


def test_obj_and_mtl_keep_polygons_labels_and_hierarchy(windowed_building, tmp_path):
    path = tmp_path / "house.obj"
    export(windowed_building, path)
    mesh = read_obj(path)
    assert set(edge_use_counts(mesh).values()) == {2}                 # closed by index in the file
    objects = sorted(set(mesh.objects))
    assert len(objects) == len(windowed_building.parts)
    areas: dict[str, float] = {}
    for face, name in zip(mesh.faces, mesh.objects):
        label = name.rsplit("_", 1)[0]
        areas[label] = areas.get(label, 0.0) + polygon_area(mesh.vertices[face])
    assert relative_gap(areas, windowed_building.area_by_label()) < 1e-6
    # groups name the building and each ancestor: a window's faces are in its wall's group
    for part in windowed_building.parts:
        if part.label in ("window", "door"):
            groups = {g for g, o in zip(mesh.groups, mesh.objects) if o == f"{part.label}_{part.id}"}
            assert groups == {f"house wall_{part.parent} {part.label}_{part.id}"}
    materials = (tmp_path / "house.mtl").read_text()
    assert all(f"newmtl {label}" in materials for label in ("wall", "roof", "ground", "window", "door"))
    assert trimesh.load(path).area == pytest.approx(sum(windowed_building.area_by_label().values()), rel=1e-6)


def test_ply_triangles_carry_label_polygon_and_parent(windowed_building, tmp_path):
    path = tmp_path / "house.ply"
    export(windowed_building, path)
    data = plyfile.PlyData.read(str(path))
    faces = data["face"]
    vertices = np.column_stack([data["vertex"][c] for c in "xyz"])
    triangles = np.vstack(faces["vertex_indices"])
    assert len(np.unique(faces["polygon"])) == len(windowed_building.parts)
    area = 0.5 * np.linalg.norm(np.cross(vertices[triangles[:, 1]] - vertices[triangles[:, 0]],
                                         vertices[triangles[:, 2]] - vertices[triangles[:, 0]]), axis=1)
    areas: dict[str, float] = {}
    for code, a in zip(faces["label"], area):
        areas[LABELS[code]] = areas.get(LABELS[code], 0.0) + a
    assert relative_gap(areas, windowed_building.area_by_label()) < 1e-6
    parent = dict(zip(faces["polygon"].tolist(), faces["parent"].tolist()))
    assert all(parent[p.id] == (-1 if p.parent is None else p.parent) for p in windowed_building.parts)
    loaded = trimesh.load(path)
    assert loaded.is_watertight and loaded.is_winding_consistent and loaded.volume > 0


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_gltf_nodes_follow_the_hierarchy_with_labels_in_extras(windowed_building, tmp_path, suffix):
    path = tmp_path / f"house{suffix}"
    export(windowed_building, path)
    document = pygltflib.GLTF2().load(str(path))
    root = document.nodes[document.scenes[0].nodes[0]]
    assert root.name == "house" and root.extras["closed"]
    by_polygon = {node.extras["polygon"]: index for index, node in enumerate(document.nodes) if node.mesh is not None}
    assert len(by_polygon) == len(windowed_building.parts)
    for part in windowed_building.parts:
        holder = root if part.parent is None else document.nodes[by_polygon[part.parent]]
        assert by_polygon[part.id] in holder.children
        assert document.nodes[by_polygon[part.id]].extras["label"] == part.label
    scene = trimesh.load(path)
    areas: dict[str, float] = {}
    for name, geometry in scene.geometry.items():
        label = name.rsplit("_", 1)[0]
        areas[label] = areas.get(label, 0.0) + geometry.area
    assert relative_gap(areas, windowed_building.area_by_label()) < 1e-6
    # upright in y-up viewers: the roof is on top
    world = scene.to_geometry() if hasattr(scene, "to_geometry") else scene.dump(concatenate=True)
    assert np.ptp(world.vertices[:, 1]) == pytest.approx(np.ptp(windowed_building.vertices[:, 2]), rel=1e-5)


def test_a_project_exports_through_load_building(tmp_path):
    from snapwright.model.project import Project
    from snapwright.synth import ScanSettings, simulate_scan

    cloud = simulate_scan(make_building("gable", 0, details=False), ScanSettings(scanners="all", density=40))
    Project.create(tmp_path / "gable.snapwright", cloud).close()
    building = load_building(tmp_path / "gable.snapwright")
    assert building.closed and {p.label for p in building.parts} == {"wall", "roof", "ground"}
    export(building, tmp_path / "gable.glb")
    assert trimesh.load(tmp_path / "gable.glb").geometry


def test_unknown_format_and_unwritable_path_are_named(windowed_building, tmp_path):
    with pytest.raises(SnapwrightError, match=r"house\.3ds: unknown model format"):
        export(windowed_building, tmp_path / "house.3ds")
    with pytest.raises(SnapwrightError, match="cannot write"):
        export(windowed_building, tmp_path / "missing" / "house.obj")


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_gltf_passes_the_khronos_validator(windowed_building, tmp_path, suffix):
    path = tmp_path / f"house{suffix}"
    export(windowed_building, path)
    report = gltf_validation(path)
    assert report["errors"] == 0 and report["warnings"] == 0, report["messages"]
