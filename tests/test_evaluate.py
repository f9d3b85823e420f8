"""Metro-style distances against hand-computed values, and watertightness."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import CUBE_FACES, unit_cube
from snapwright.evaluate import evaluate_against_points, evaluate_against_reference, watertightness
from snapwright.geometry import triangulate_polygon
from snapwright.io import PointCloud, PolygonMesh
from snapwright.synth.parts import ConvexPart, Halfspace, gabled

SQRT3 = np.sqrt(3.0)


def test_model_against_itself_is_zero(cube):
    result = evaluate_against_reference(cube, cube, samples=5000)
    for side in ("model_to_reference", "reference_to_model"):
        assert result[side]["max"] < 1e-12
    assert result["polygons"] == 6 and result["boundary_edges"] == 0 and result["nonmanifold_edges"] == 0


def test_unit_cube_against_shifted_cube_matches_hand_computation(cube):
    # Shift by t = 0.1 along z.  Model-to-reference, per face of the shifted cube:
    #   top (area 1): every point is t above the reference top          -> integral t
    #   four sides: the part above z = 1 (height t) is at distance s    -> 4 * t^2 / 2
    #   bottom (inside the reference): distance min(t, distance to the square's border);
    #   the area farther than s from the border is (1 - 2s)^2, so the integral is
    #   int_0^t (1 - 2s)^2 ds = (1 - (1 - 2t)^3) / 6.
    # The mean is the sum over the total area 6; by symmetry the reverse direction is the same.
    t = 0.1
    mean = (t + 2 * t * t + (1 - (1 - 2 * t) ** 3) / 6) / 6
    result = evaluate_against_reference(unit_cube((0, 0, t)), cube, samples=200_000)
    for side in ("model_to_reference", "reference_to_model"):
        assert result[side]["mean"] == pytest.approx(mean / SQRT3, rel=0.01)
        assert result[side]["max"] == pytest.approx(t / SQRT3, rel=1e-4)
        assert result[side]["min"] == pytest.approx(0, abs=1e-12)
    assert result["diagonal"] == pytest.approx(SQRT3)


L_SHAPE = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]], dtype=float)


def test_concave_face_is_ear_clipped_not_fanned():
    for start in range(6):  # a fan from the reflex corner (index 3) would cover the notch
        ring = np.roll(L_SHAPE, -start, axis=0)
        triangles = triangulate_polygon(ring)
        corners = ring[triangles]
        area = 0.5 * np.abs(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])[:, 2]).sum()
        assert area == pytest.approx(3.0)


def test_concave_face_distances():
    reference = PolygonMesh(L_SHAPE, [list(range(6))])
    lifted = PolygonMesh(L_SHAPE + [0, 0, 0.05], [list(range(6))])
    result = evaluate_against_reference(lifted, reference, samples=20_000)
    diagonal = np.sqrt(8.0)
    for side in ("model_to_reference", "reference_to_model"):
        assert result[side]["mean"] == pytest.approx(0.05 / diagonal, rel=1e-4)
        assert result[side]["max"] == pytest.approx(0.05 / diagonal, rel=1e-4)
    # a point above the notch is nearest to the notch's edges, not to a triangle covering it
    notch = PointCloud(np.array([[1.5, 1.5, 0.0], [0.5, 0.5, 0.0]]))
    points = evaluate_against_points(reference, notch)["points_to_model"]
    assert points["max"] * np.hypot(1, 1) == pytest.approx(0.5, rel=1e-6)
    assert points["min"] == pytest.approx(0, abs=1e-12)


def _house(grow: float) -> PolygonMesh:
    part = gabled(0, 12, 0, 8, 0, 6, 9, "house")
    grown = ConvexPart([Halfspace(h.normal, h.offset + grow, h.label) for h in part.halfspaces], "grown")
    vertices, faces = [], []
    for face in grown.faces:
        faces.append(list(range(len(vertices), len(vertices) + len(face.ring))))
        vertices.extend(face.ring)
    return PolygonMesh(np.array(vertices), faces)


def test_model_offset_by_one_percent_of_the_diagonal():
    reference = _house(0.0)
    model = _house(0.01 * reference.diagonal)  # every face moved outwards by 1% of the diagonal
    result = evaluate_against_reference(model, reference, samples=100_000)
    assert result["reference_to_model"]["mean"] == pytest.approx(0.01, abs=0.0005)
    assert result["model_to_reference"]["mean"] == pytest.approx(0.01, abs=0.0005)


def test_watertightness_counts_holes_and_nonmanifold_edges(cube):
    assert watertightness(cube).closed
    open_box = PolygonMesh(cube.vertices, CUBE_FACES[:-1])
    assert watertightness(open_box).boundary_edges == 4
    # a separate copy of every vertex per face: welding makes it closed again
    soup_vertices = np.concatenate([cube.vertices[f] for f in CUBE_FACES])
    soup = PolygonMesh(soup_vertices, [list(range(4 * i, 4 * i + 4)) for i in range(6)])
    assert watertightness(soup).closed
    # a fin on the top edge: three faces share it
    fin = PolygonMesh(np.vstack([cube.vertices, [[0, 0, 2], [1, 0, 2]]]), CUBE_FACES + [[4, 5, 9, 8]])
    closed = watertightness(fin)
    assert closed.nonmanifold_edges == 1 and closed.boundary_edges == 3


def test_t_junction_counts_as_closed_but_is_reported(cube):
    # split the top face in two with a vertex in the middle of two top edges
    vertices = np.vstack([cube.vertices, [[0.5, 0, 1], [0.5, 1, 1]]])
    faces = [f for i, f in enumerate(CUBE_FACES) if i != 1] + [[4, 8, 9, 7], [8, 5, 6, 9]]
    closed = watertightness(PolygonMesh(vertices, faces))
    assert closed.closed and closed.t_junctions == 2
