"""The snap's final accuracy: gaps along exact planes are closed by moving vertices, not planes.

Phase 1 fits planes to thousands of points, so they are far more precise than the polygons'
corners, which lie a noise deviation or more off. A soup whose planes are exact but whose corners
are centimetres off along them can close on the true planes' crossings; a snap that closes it by
turning planes instead loses the planes' accuracy (issue 4's millimetre budget).
"""

from __future__ import annotations

import numpy as np
import pytest

from snapwright.model import PlanarPolygon, Plane
from snapwright.snap import SnapSettings, Soup, snap

LENGTH, DEPTH, HEIGHT = 4.0, 3.0, 2.0
DIAGONAL = float(np.sqrt(LENGTH ** 2 + DEPTH ** 2 + HEIGHT ** 2))
# a box without its bottom: four walls facing out and a flat roof
FACES = [((0, -1, 0), 0.0), ((1, 0, 0), LENGTH), ((0, 1, 0), DEPTH), ((-1, 0, 0), 0.0), ((0, 0, 1), HEIGHT)]


def face_ring(plane: Plane) -> np.ndarray:
    """The corners of the box face on ``plane`` in its frame, counter-clockwise (facing along the normal)."""
    corners = np.array([(x, y, z) for x in (0, LENGTH) for y in (0, DEPTH) for z in (0, HEIGHT)], dtype=np.float64)
    ring = plane.to_2d(corners[np.isclose(plane.distance(corners), 0)])
    offset = ring - ring.mean(axis=0)
    return ring[np.argsort(np.arctan2(offset[:, 1], offset[:, 0]))]


def soup_on_exact_planes(gap: float, seed: int) -> tuple[list[PlanarPolygon], list[Plane]]:
    """The box's faces on their true planes, every corner moved up to ``gap`` along its face."""
    rng = np.random.default_rng(seed)
    polygons, planes = [], []
    for segment, (normal, offset) in enumerate(FACES):
        plane = Plane(np.asarray(normal, dtype=np.float64), offset)
        ring = face_ring(plane)
        polygons.append(PlanarPolygon(plane, ring + rng.uniform(-gap, gap, ring.shape), [], segment))
        planes.append(plane)
    return polygons, planes


@pytest.mark.parametrize("seed", [0, 2, 5])
def test_planes_of_an_exact_box_stay_where_they_are_while_its_gaps_close(seed):
    polygons, planes = soup_on_exact_planes(gap=0.08, seed=seed)
    soup = Soup.from_polygons(polygons)
    state = snap(soup, SnapSettings(r_max=0.04 * DIAGONAL, length_unit=DIAGONAL / 30))
    # the roof's four corners and the walls' four top corners meet, the gaps are closed
    assert len(state.matches.vv) >= 8 and state.report["largest_gap"] < 1e-4
    positions = soup.positions()
    drift = [np.abs(plane.distance(positions[soup.polygon == i])).max() for i, plane in enumerate(planes)]
    # closing by turning the walls left them 2 to 2.8 mm off
    assert max(drift) < 3e-4, drift


def two_steps(heights: tuple[float, float]) -> list[PlanarPolygon]:
    """Two 2 x 2 m squares side by side facing up, at ``heights``: one step in a flat roof."""
    return [PlanarPolygon(Plane(np.array([0.0, 0.0, 1.0]), z), np.array([(x0, 0), (x0 + 2, 0), (x0 + 2, 2), (x0, 2.0)]),
                          [], segment) for segment, (x0, z) in enumerate(zip((0.0, 2.0), heights))]


def test_where_planes_must_give_the_one_with_fewer_points_gives():
    rng = np.random.default_rng(0)
    counts = (2000, 200)
    points = np.concatenate([np.column_stack([rng.uniform(x0, x0 + 2, n), rng.uniform(0, 2, n), np.full(n, z)])
                             for x0, z, n in zip((0.0, 2.0), (0.0, 0.004), counts)])
    segments = np.repeat([0, 1], counts)
    settings = SnapSettings(r_max=0.1, length_unit=0.2)
    moved = {}
    for evidence in ({}, {"points": points, "point_segments": segments}):
        polygons = two_steps((0.0, 0.004))
        soup = Soup.from_polygons(polygons)
        state = snap(soup, settings, **evidence)
        assert len(state.matches.vv) == 2 and state.report["largest_gap"] < 1e-5   # the step is closed
        positions = soup.positions()
        moved[bool(evidence)] = [np.abs(p.plane.distance(positions[soup.polygon == i])).max()
                                 for i, p in enumerate(polygons)]
    # held at their vertices, the two squares meet half way; held at their points, the square
    # with a tenth of the points takes nearly all of the 4 mm
    assert moved[False][0] == pytest.approx(moved[False][1], rel=0.2)
    assert moved[True][0] < 0.2 * moved[True][1] and moved[True][0] + moved[True][1] >= 0.0039


def roof_with_a_small_wall(seed: int = 0) -> tuple[list[PlanarPolygon], np.ndarray, np.ndarray, Plane]:
    """A 4 x 4 m flat roof of 4000 points and a 1 x 0.3 m wall of 40 points (noise 5 cm) hanging
    from its edge y = 0, the wall on the least-squares plane of its points (7 degrees off the
    vertical for seed 0); also the points, their segments and the wall's true plane."""
    rng = np.random.default_rng(seed)
    wall = np.column_stack([rng.uniform(1.5, 2.5, 40), rng.normal(0, 0.05, 40), rng.uniform(1.7, 2.0, 40)])
    roof = np.column_stack([rng.uniform(0, 4, 4000), rng.uniform(0, 4, 4000), 2 + rng.normal(0, 0.002, 4000)])
    centre = wall.mean(axis=0)
    normal = np.linalg.eigh(np.cov((wall - centre).T))[1][:, 0]
    normal *= -np.sign(normal[1])   # facing -y, out of the building
    planes = [Plane(np.array([0.0, 0.0, 1.0]), 2.0), Plane(normal, float(normal @ centre))]
    corners = [np.array([(0, 0, 2), (4, 0, 2), (4, 4, 2), (0, 4, 2.0)]),
               np.array([(1.5, 0, 1.7), (2.5, 0, 1.7), (2.5, 0, 2.0), (1.5, 0, 2.0)])]
    polygons = []
    for segment, (plane, ring) in enumerate(zip(planes, corners)):
        flat = plane.to_2d(ring)
        area = np.sum(flat[:, 0] * np.roll(flat[:, 1], -1) - np.roll(flat[:, 0], -1) * flat[:, 1])
        polygons.append(PlanarPolygon(plane, flat if area > 0 else flat[::-1], [], segment))
    return polygons, np.concatenate([roof, wall]), np.repeat([0, 1], [4000, 40]), Plane(np.array([0.0, -1, 0]), 0.0)


def test_the_polish_squares_a_small_face_within_its_normal_s_uncertainty(monkeypatch):
    from snapwright.snap import optimize
    tilts = {}
    for sigmas in (0.0, optimize.RIGHT_ANGLE_SIGMAS):
        monkeypatch.setattr(optimize, "RIGHT_ANGLE_SIGMAS", sigmas)
        polygons, points, segments, truth = roof_with_a_small_wall()
        soup = Soup.from_polygons(polygons)
        snap(soup, SnapSettings(r_max=0.3, length_unit=0.19), points=points, point_segments=segments)
        tilts[sigmas] = np.degrees(np.arccos(abs(float(soup.normals()[1] @ truth.normal))))
    start = np.degrees(np.arccos(abs(float(polygons[1].plane.normal @ truth.normal))))
    # the fit is 7 degrees off square, 1.2 of its standard deviations (6 degrees): outside the
    # polish's 5 degree window once the rounds squared it to 5.9, inside the window its tilt gives
    assert start > 7 and tilts[0.0] > 5.5 and tilts[optimize.RIGHT_ANGLE_SIGMAS] < 5.0, (start, tilts)
