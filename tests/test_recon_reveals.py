"""A recessed window's reveals are left to the openings stage (issue 4, the tower with details).

Phase 1's second look (recon.small_faces) finds a window's reveals as small faces; snapped with their
wall they became open fragments and folds (8 extra polygons, max 0.0017 -> 0.0135 on the tower, seed
1). recon.recesses models them from the points once the wall is closed, so the pipeline leaves out
of the snap the small faces that lie behind a wall inside an opening; a small face at a wall's
convex corner (a dormer's cheek behind its front) keeps its segment.
"""

from __future__ import annotations

import numpy as np

from snapwright.model import Plane
from snapwright.recon.small_faces import faces_in_openings

NOISE = 0.02
SPACING = 0.05
DEPTH = 0.35                         # the pane behind the wall's plane y = 0 (the building at y > 0)
WINDOW = ((2.0, 3.2), (1.0, 2.4))    # the opening's x and z ranges on a 6 x 4 m wall
BAND = 0.4                           # the openings stage's reach behind the wall
CELL = 5 * SPACING


def _sample(rng, corner, edge_a, edge_b, normal):
    """Noisy points at SPACING on the rectangle corner + [0, 1] edge_a + [0, 1] edge_b, with normals."""
    area = np.linalg.norm(np.cross(edge_a, edge_b))
    count = int(area / SPACING ** 2)
    a, b = rng.uniform(0, 1, (2, count))
    points = corner + np.outer(a, edge_a) + np.outer(b, edge_b) + rng.normal(0, NOISE, (count, 3))
    return points, np.tile(normal, (count, 1)).astype(float)


def _wall_with_window(seed, depth=DEPTH):
    """(points, normals, members, planes): the wall (segment 0, holding the pane's points as the RANSAC
    band makes it when the pane is ``depth`` behind it within BAND), its four reveals (1-4), a cheek at
    its right end running back (5) and, for a deeper pane, the pane as a segment of its own (6)."""
    pane_in_wall = depth <= BAND
    rng = np.random.default_rng(seed)
    (x0, x1), (z0, z1) = WINDOW
    out, back = np.array([0, -1.0, 0]), np.array([0, depth, 0])
    wall = [_sample(rng, np.array(c), np.array(a), np.array(b), out) for c, a, b in (
        ((0, 0, 0), (6, 0, 0), (0, 0, z0)), ((0, 0, z1), (6, 0, 0), (0, 0, 4 - z1)),
        ((0, 0, z0), (x0, 0, 0), (0, 0, z1 - z0)), ((x1, 0, z0), (6 - x1, 0, 0), (0, 0, z1 - z0)))]
    pane = _sample(rng, np.array([x0, depth, z0]), np.array([x1 - x0, 0, 0]), np.array([0, 0, z1 - z0]), out)
    reveals = [_sample(rng, np.array(c), back, np.array(e), np.array(n)) for c, e, n in (
        ((x0, 0, z0), (0, 0, z1 - z0), (1, 0, 0)), ((x1, 0, z0), (0, 0, z1 - z0), (-1, 0, 0)),
        ((x0, 0, z0), (x1 - x0, 0, 0), (0, 0, 1)), ((x0, 0, z1), (x1 - x0, 0, 0), (0, 0, -1)))]
    cheek = _sample(rng, np.array([6.0, 0, 1.0]), back, np.array([0, 0, 1.4]), np.array([1.0, 0, 0]))
    parts = [wall + ([pane] if pane_in_wall else []), *([r] for r in reveals), [cheek]]
    if not pane_in_wall:
        parts.append([pane])
    points, normals, members, start = [], [], [], 0
    for part in parts:
        points += [p for p, _ in part]
        normals += [n for _, n in part]
        count = sum(len(p) for p, _ in part)
        members.append(np.arange(start, start + count))
        start += count
    planes = [Plane(out, 0.0), Plane(np.array([1.0, 0, 0]), x0), Plane(np.array([-1.0, 0, 0]), -x1),
              Plane(np.array([0, 0, 1.0]), z0), Plane(np.array([0, 0, -1.0]), -z1), Plane(np.array([1.0, 0, 0]), 6.0)]
    if not pane_in_wall:
        planes.append(Plane(out, -depth))
    return np.vstack(points), np.vstack(normals), members, planes


def test_reveals_inside_a_window_are_left_to_the_openings_and_a_cheek_at_the_corner_is_not():
    for seed in range(3):
        points, normals, members, planes = _wall_with_window(seed)
        small = {1, 2, 3, 4, 5}
        assert all(len(members[k]) < 0.1 * len(members[0]) for k in small)
        found = faces_in_openings(small, planes, members, points, normals, NOISE, BAND, CELL)
        assert found == {1, 2, 3, 4}, f"seed {seed}: {sorted(found)}"


def test_reveals_of_a_pane_beyond_the_openings_reach_stay_in_phase_1():
    """A pane deeper than the openings stage looks (0.6 m, its reveals' mean 0.3 m within the reach)
    is a segment of its own: no points inside the opening within the reach, so its reveals stand at
    an edge of what the openings stage sees and stay for the snap to close the hole."""
    points, normals, members, planes = _wall_with_window(0, depth=0.6)
    assert faces_in_openings({1, 2, 3, 4, 5}, planes, members, points, normals, NOISE, BAND, CELL) == set()
