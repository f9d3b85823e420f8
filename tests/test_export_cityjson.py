"""CityJSON export: read back with cjio, checked by cjval, the shell's topology on the file's indices."""

from __future__ import annotations

import dataclasses
import json
import subprocess
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from snapwright.errors import SnapwrightError
from snapwright.export import Building, export
from snapwright.export.cityjson import write_cityjson

# cjio makes json print every float with 6 decimals, process-wide, when imported: undo it so the
# other tests' JSON stays exact
_c_make_encoder = json.encoder.c_make_encoder
from cjio import cityjson  # noqa: E402
json.encoder.c_make_encoder = _c_make_encoder
vars(json.encoder).pop("float", None)      # cjio's shadow of the built-in float

CJVAL = Path(__file__).resolve().parents[1] / ".tools" / "bin" / "cjval"
SEMANTIC_TYPES = {"ground": "GroundSurface", "wall": "WallSurface", "roof": "RoofSurface",
                  "window": "Window", "door": "Door", "balcony": "WallSurface"}


def written(building: Building, tmp_path: Path, **options) -> Path:
    path = tmp_path / f"{building.name}.city.json"
    write_cityjson(building, path, **options)
    return path


def load(path: Path) -> cityjson.CityJSON:
    with open(path, encoding="utf-8") as file:
        return cityjson.reader(file)


def only_geometry(model: cityjson.CityJSON) -> dict:
    (city_object,) = model.j["CityObjects"].values()
    assert city_object["type"] == "Building"
    (geometry,) = city_object["geometry"]
    assert geometry["lod"] == "2.2"
    return geometry


def surfaces_of(geometry: dict) -> list[list[list[int]]]:
    return geometry["boundaries"][0] if geometry["type"] == "Solid" else geometry["boundaries"]


def semantic_of_surface(geometry: dict) -> list[dict]:
    values = geometry["semantics"]["values"]
    values = values[0] if geometry["type"] == "Solid" else values
    return [geometry["semantics"]["surfaces"][index] for index in values]


def decoded(path: Path) -> tuple[dict, np.ndarray]:
    """The geometry and the real coordinates of the vertices, decoded by cjio."""
    model = load(path)
    assert model.decompress()
    return only_geometry(model), np.asarray(model.j["vertices"], dtype=np.float64)


def ring_area(points: np.ndarray) -> float:
    newell = np.cross(points, np.roll(points, -1, axis=0)).sum(axis=0)
    return 0.5 * float(np.linalg.norm(newell))


def surface_area(rings: list[list[int]], vertices: np.ndarray) -> float:
    exterior, *holes = rings
    return ring_area(vertices[exterior]) - sum(ring_area(vertices[hole]) for hole in holes)


def cjval_report(path: Path) -> dict:
    if not CJVAL.exists():
        pytest.fail(f"the CityJSON validator is missing at {CJVAL}: build it with `make .tools/bin/cjval`")
    # --report prints JSON and exits 0 whatever it found: the verdict is in the report
    run = subprocess.run([str(CJVAL), "--report", str(path)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


def assert_valid(path: Path) -> None:
    report = cjval_report(path)
    failed = {name: check["errors"] for group in report["checks"].values() for name, check in group.items()
              if check["valid"] is False}
    assert report["valid"] and not report["has_warnings"], failed


def test_round_trip_keeps_surfaces_areas_and_hierarchy(windowed_building, tmp_path):
    geometry, vertices = decoded(written(windowed_building, tmp_path))
    surfaces, semantics = surfaces_of(geometry), semantic_of_surface(geometry)
    assert len(surfaces) == len(semantics) == len(windowed_building.parts)

    areas: dict[str, float] = {}
    for rings, semantic in zip(surfaces, semantics):
        areas[semantic["type"]] = areas.get(semantic["type"], 0.0) + surface_area(rings, vertices)
    expected: dict[str, float] = {}
    for label, area in windowed_building.area_by_label().items():
        expected[SEMANTIC_TYPES[label]] = expected.get(SEMANTIC_TYPES[label], 0.0) + area
    assert areas.keys() == expected.keys()
    for kind, area in expected.items():
        assert areas[kind] == pytest.approx(area, rel=1e-6), kind

    all_semantics = geometry["semantics"]["surfaces"]
    index_of = {semantic["snapwright_id"]: index for index, semantic in enumerate(all_semantics)}
    openings = [p for p in windowed_building.parts if p.label in ("window", "door")]
    assert len(openings) == 3
    for part in openings:
        semantic = all_semantics[index_of[part.id]]
        wall = index_of[part.parent]
        assert semantic["type"] == SEMANTIC_TYPES[part.label]
        assert semantic["parent"] == wall
        assert index_of[part.id] in all_semantics[wall]["children"]


def test_file_passes_cjval(windowed_building, tmp_path):
    assert_valid(written(windowed_building, tmp_path, crs="EPSG:7415", offset=(85000.0, 446000.0, -2.5)))


def test_closed_model_is_a_manifold_consistently_oriented_solid(windowed_building, tmp_path):
    model = load(written(windowed_building, tmp_path))
    geometry = only_geometry(model)
    assert windowed_building.closed and geometry["type"] == "Solid"
    (shell,) = geometry["boundaries"]
    vertices = [tuple(v) for v in model.j["vertices"]]
    assert len(set(vertices)) == len(vertices)
    edges = Counter()
    for surface in shell:
        for ring in surface:
            assert all(a != b for a, b in zip(ring, ring[1:] + ring[:1])), ring
            edges.update(zip(ring, ring[1:] + ring[:1]))
    assert all(count == 1 for count in edges.values())
    assert all(edges[(b, a)] == 1 for a, b in edges)


def test_open_model_is_a_multisurface(windowed_building, tmp_path):
    roof = next(p for p in windowed_building.parts if p.label == "roof")
    open_building = dataclasses.replace(windowed_building, name="open",
                                        parts=[p for p in windowed_building.parts if p is not roof], closed=False)
    path = written(open_building, tmp_path)
    geometry = only_geometry(load(path))
    assert geometry["type"] == "MultiSurface"
    assert len(surfaces_of(geometry)) == len(semantic_of_surface(geometry)) == len(open_building.parts)
    assert_valid(path)


def test_crs_and_offset_georeference_the_coordinates(windowed_building, tmp_path):
    offset = (85000.25, 446000.5, -3.0)
    path = tmp_path / "house.json"
    export(windowed_building, path, crs="EPSG:7415", offset=offset)      # by extension, as the CLI does
    assert load(path).j["metadata"]["referenceSystem"] == "https://www.opengis.net/def/crs/EPSG/0/7415"
    geometry, vertices = decoded(path)
    scale = json.loads(path.read_text(encoding="utf-8"))["transform"]["scale"]
    assert max(scale) <= 1e-3
    for part, rings in zip(windowed_building.parts, surfaces_of(geometry)):
        for mine, theirs in zip(part.rings, rings):
            np.testing.assert_allclose(vertices[theirs] - offset, windowed_building.vertices[mine], rtol=0, atol=1e-6)


@pytest.mark.parametrize("crs", ["EPSG:abc", "7415", "EPSG:", ""])
def test_malformed_crs_is_refused(windowed_building, tmp_path, crs):
    with pytest.raises(SnapwrightError, match="--crs"):
        write_cityjson(windowed_building, tmp_path / "house.json", crs=crs)
    assert not (tmp_path / "house.json").exists()


def test_model_without_polygons_is_refused(windowed_building, tmp_path):
    empty = dataclasses.replace(windowed_building, parts=[])
    with pytest.raises(SnapwrightError, match="no polygons"):
        write_cityjson(empty, tmp_path / "house.json")


def test_unwritable_path_names_it(windowed_building, tmp_path):
    path = tmp_path / "missing" / "house.json"
    with pytest.raises(SnapwrightError) as raised:
        write_cityjson(windowed_building, path)
    assert str(path) in str(raised.value)


def test_corners_closer_than_the_grid_become_one_vertex(windowed_building, tmp_path):
    # a copy of one corner, a hair away, put after it into one ring: on the grid they coincide
    building = windowed_building
    wall = building.parts[0]
    corner = wall.rings[0][1]
    near = len(building.vertices)
    vertices = np.vstack([building.vertices, building.vertices[corner] + 1e-10])
    ring = wall.rings[0][:2] + [near] + wall.rings[0][2:]
    parts = [dataclasses.replace(wall, rings=[ring, *wall.rings[1:]]), *building.parts[1:]]
    path = written(dataclasses.replace(building, vertices=vertices, parts=parts), tmp_path)
    model = load(path)
    (shell,) = only_geometry(model)["boundaries"]
    assert len(shell[0][0]) == len(wall.rings[0])
    assert len(model.j["vertices"]) == len(building.vertices)
    assert_valid(path)


def test_written_file_survives_cjio_float_formatting(windowed_building, tmp_path, monkeypatch):
    # what cjio does to json on import: every float printed with 6 decimals
    class SixDecimals(float):
        __repr__ = staticmethod(lambda x: format(x, ".6f"))
    monkeypatch.setattr(json.encoder, "c_make_encoder", None)
    monkeypatch.setattr(json.encoder, "float", SixDecimals, raising=False)
    offset = (85000.123456, 446000.5, 0.0)
    path = written(windowed_building, tmp_path, offset=offset)
    monkeypatch.undo()
    _, vertices = decoded(path)
    used = np.unique(np.concatenate([r for p in windowed_building.parts for r in p.rings]))
    np.testing.assert_allclose(np.sort(vertices - offset, axis=0), np.sort(windowed_building.vertices[used], axis=0),
                               rtol=0, atol=1e-6)
