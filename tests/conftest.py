"""Shared test data: small clouds and meshes with known geometry."""

from __future__ import annotations

import numpy as np
import pytest

from snapwright.io import PointCloud, PolygonMesh

CUBE_FACES = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]


def unit_cube(offset=(0.0, 0.0, 0.0)) -> PolygonMesh:
    corners = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=float)
    corners = corners[[0, 1, 3, 2, 4, 5, 7, 6]]  # counter-clockwise bottom, then top
    return PolygonMesh(corners + np.asarray(offset), CUBE_FACES, ["ground", "roof", "wall", "wall", "wall", "wall"],
                       [f"face{i}" for i in range(6)])


@pytest.fixture
def cube() -> PolygonMesh:
    return unit_cube()


@pytest.fixture
def cloud() -> PointCloud:
    rng = np.random.default_rng(42)
    normals = rng.normal(size=(500, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return PointCloud(rng.uniform(-50, 50, (500, 3)) + [1000.0, 2000.0, 10.0], normals,
                      rng.integers(0, 256, (500, 3)).astype(np.uint8),
                      {"label": rng.integers(0, 6, 500).astype(np.uint8), "weight": rng.random(500)})


@pytest.fixture
def windowed_building(tmp_path):
    """A closed gable house, two windows and a door connected into its front wall, as a Building."""
    from snapwright.export import building_of_project
    from snapwright.model.project import Project
    from snapwright.synth.models import building_with_windows

    polygons, groups = building_with_windows("gable", 0, columns=3, door=True)
    project = Project.from_polygons(tmp_path / "windows.snapwright", polygons, r_max=0.1)
    wall, *openings = groups[0]
    for child in openings:
        project.apply({"op": "connect", "child": child, "parent": wall})
    assert project.closed
    building = building_of_project(project, "house")
    project.close()
    return building
