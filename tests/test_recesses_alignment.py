"""Edges of recessed openings placed together only where each one's own points agree (issue 4:
on the balconies house a door's head went to the windows' head line 0.17 m above it)."""

from __future__ import annotations

import numpy as np

from snapwright.model import Plane
from snapwright.recon.recesses import align_edges, find_recesses

SIGMA = 0.136          # metres: the accept_snap noise (0.005 D) on the balconies house
DENSITY = 300.0        # points per square metre, as its walls are scanned
DEPTH = 0.1            # the panes' depth behind the wall: less than the noise
WIDTH, HEIGHT = 18.0, 6.5
# walls facing three ways: u is horizontal on each, v runs up it
WALLS = [Plane(np.array(normal), 0.0) for normal in ([0.0, -1.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])]
# a storey's windows (u0, v0, u1, v1), 1.2 x 1.5 m, sills at 0.9 m and heads at 2.4 m
STOREY = [(1.0 + 2.6 * k, 0.9, 2.2 + 2.6 * k, 2.4) for k in range(6)]


def _facade(rng, plane: Plane, openings: list) -> tuple[np.ndarray, tuple]:
    """Noisy points of a wall [0, WIDTH] x [0, HEIGHT] in ``plane``'s frame with ``openings``
    DEPTH behind it, and its reveals' points with their normals (facing into the openings)."""
    count = rng.poisson(DENSITY * WIDTH * HEIGHT)
    local = np.column_stack([rng.uniform(0, WIDTH, count), rng.uniform(0, HEIGHT, count), np.zeros(count)])
    reveals, facing = [], []
    for u0, v0, u1, v1 in openings:
        inside = (local[:, 0] > u0) & (local[:, 0] < u1) & (local[:, 1] > v0) & (local[:, 1] < v1)
        local[inside, 2] = -DEPTH
        for axis, at, low, high, way in ((0, u0, v0, v1, 1), (0, u1, v0, v1, -1), (1, v0, u0, u1, 1),
                                         (1, v1, u0, u1, -1)):
            many = rng.poisson(DENSITY * (high - low) * DEPTH)
            side = np.empty((many, 3))
            side[:, axis], side[:, 1 - axis], side[:, 2] = at, rng.uniform(low, high, many), rng.uniform(-DEPTH, 0, many)
            reveals.append(side)
            facing.append(np.tile(np.eye(3)[axis] * way, (many, 1)))

    def world(frame: np.ndarray, origin: np.ndarray) -> np.ndarray:
        return origin + frame[:, :1] * plane.u + frame[:, 1:2] * plane.v + frame[:, 2:] * plane.normal

    noisy = lambda points: points + rng.normal(0, SIGMA, points.shape)    # noqa: E731
    return (world(noisy(local), plane.origin),
            (world(noisy(np.concatenate(reveals)), plane.origin), world(np.concatenate(facing), np.zeros(3))))


def _found(seed: int, openings: list[list]) -> list:
    """(plane, recesses) per wall of WALLS with its ``openings``, as align_edges takes them."""
    rng = np.random.default_rng(seed)
    walls = []
    for plane, own in zip(WALLS, openings):
        points, reveals = _facade(rng, plane, own)
        walls.append((plane, find_recesses(plane, points, SIGMA, reveals)))
    return walls


def _nearest(walls: list, wall: int, opening: tuple):
    """The recess of ``walls[wall]`` nearest ``opening`` (u0, v0, u1, v1)."""
    centre = np.reshape(opening, (2, 2)).mean(axis=0)
    return min(walls[wall][1], key=lambda r: np.linalg.norm(r.box.mean(axis=0) - centre))


def test_an_edge_scatters_by_its_standard_error():
    # the type test (sizes alike within SIZE_Z standard errors) and the agreement test rest on
    # the sum of squares' curvature; over 144 edges the errors' spread in units of it is near 1
    errors = []
    for seed in range(2):
        walls = _found(seed, [STOREY] * len(WALLS))
        for wall in range(len(WALLS)):
            for opening in STOREY:
                recess, truth = _nearest(walls, wall, opening), np.reshape(opening, (2, 2))
                errors += [(edge.position - truth[side, axis]) / edge.standard_error()
                           for (axis, side), edge in recess.edges.items()]
    assert len(errors) == 2 * len(WALLS) * len(STOREY) * 4
    assert 0.7 < np.std(errors) < 1.5 and abs(np.mean(errors)) < 0.5, (np.std(errors), np.mean(errors))


def test_a_head_whose_own_points_put_it_off_the_storeys_line_keeps_its_own_place():
    # an opening chained to the storey's heads (its head 0.15 m under them, within 4 sigma; its
    # size alike): about 4.5 of its standard errors off the line. The sum over the 19 heads rises
    # past the line test with it, so without the test of each edge none would be placed together
    odd = (16.0, 0.9, 17.2, 2.25)
    walls = _found(0, [STOREY + [odd], STOREY, STOREY])
    recess = _nearest(walls, 0, odd)
    own = recess.box.copy()
    assert abs(own[1, 1] - odd[3]) < 0.06 and sum(len(r) for _, r in walls) == 19
    align_edges(walls, SIGMA)
    assert recess.box[1, 1] == own[1, 1]
    heads = {float(_nearest(walls, wall, opening).box[1, 1]) for wall in range(3) for opening in STOREY}
    assert len(heads) == 1 and abs(heads.pop() - 2.4) < 0.03


def test_one_width_keeps_windows_above_one_another_in_line():
    # the sides' lines put the windows of a column on one centre; the common width keeps it
    upper = [(u0, v0 + 3.0, u1, v1 + 3.0) for u0, v0, u1, v1 in STOREY]
    walls = _found(0, [STOREY + upper] * len(WALLS))
    align_edges(walls, SIGMA)
    widths = []
    for wall in range(len(WALLS)):
        for low, high in zip(STOREY, upper):
            below, above = _nearest(walls, wall, low), _nearest(walls, wall, high)
            assert np.array_equal(below.box[:, 0], above.box[:, 0])
            assert np.abs(below.box[:, 0] - [low[0], low[2]]).max() < 0.05
            widths += [np.ptp(below.box[:, 0]), np.ptp(above.box[:, 0])]
    assert np.ptp(widths) < 1e-9 and abs(widths[0] - 1.2) < 0.03
