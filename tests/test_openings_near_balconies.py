"""Openings and outlines on the walls of a house with balconies (issue 4: max <= 0.003 D).

A balcony's wall is scanned thinly (the slab shadows it), its panes stand out of the noise by
little more than a cell's threshold, the slab's underside faces down over the door below it like
the door's head reveal, and a balcony side face's noise tail joins the wall's segment.
"""

from __future__ import annotations

import numpy as np
import shapely

from snapwright.model import Plane
from snapwright.recon.edges import refine_edges, without_sparse_spikes
from snapwright.recon.recesses import find_recesses

SIGMA = 0.136          # metres: the accept_snap noise (0.005 D) on the balconies house
DEPTH = 0.1            # the pane's depth behind the wall
WALL = Plane(np.array([0.0, -1.0, 0.0]), 0.0)     # the front wall y = 0; u = x, v = z


def _wall(rng, density: float, width: float, height: float, panes: list) -> np.ndarray:
    """Noisy points of a wall (x in [0, width], z in [0, height]) with ``panes`` (x0, x1, z0, z1)
    DEPTH behind it."""
    count = rng.poisson(density * width * height)
    points = np.column_stack([rng.uniform(0, width, count), np.zeros(count), rng.uniform(0, height, count)])
    for x0, x1, z0, z1 in panes:
        inside = (points[:, 0] > x0) & (points[:, 0] < x1) & (points[:, 2] > z0) & (points[:, 2] < z1)
        points[inside, 1] = DEPTH
    return points + rng.normal(0, SIGMA, points.shape)


def test_panes_on_a_thinly_scanned_wall_are_each_found_once():
    # a cell of 16 points on a pane stands out by about 2.9 standard errors, near the
    # 2.5 of a cell flagged on its own, so the flagged cells lie apart; grown through their
    # neighbours they make one region per pane, and detections that meet are one opening
    panes = [(1.0 + 3.2 * k, 2.3 + 3.2 * k, z, z + 1.36) for k in range(4) for z in (0.9, 3.9, 6.9)]
    for seed in range(2):
        found = find_recesses(WALL, _wall(np.random.default_rng(seed), 300.0, 13.5, 9.0, panes), SIGMA)
        behind = sorted((r for r in found if r.depth > 0), key=lambda r: tuple(np.round(r.box[0], 1)))
        assert len(behind) == len(panes), len(behind)
        nearest = [min(range(len(behind)), key=lambda k: np.linalg.norm(
            behind[k].box.mean(axis=0) - [(x0 + x1) / 2, (z0 + z1) / 2])) for x0, x1, z0, z1 in panes]
        assert len(set(nearest)) == len(panes)          # none found twice, none missed
        for k, (x0, x1, z0, z1) in zip(nearest, panes):
            # an edge of one pane (not aligned with others) rests on a few hundred points of its
            # blurred step: a standard error of about 0.05 m, so 48 edges within 5 of them
            assert np.abs(behind[k].box - [[x0, z0], [x1, z1]]).max() < 0.25, (behind[k].box, (x0, x1, z0, z1))


def test_a_slab_over_a_door_is_not_taken_for_its_head_reveal():
    rng = np.random.default_rng(3)
    door = (1.0, 2.0, 0.2, 2.2)
    points = _wall(rng, 330.0, 3.0, 4.0, [door])
    # the door's head reveal faces down, between the wall and the pane; the slab's underside faces
    # down too, 0.6 m above the head and running 1.2 m out in front of the wall
    head = np.column_stack([rng.uniform(1.0, 2.0, 40), rng.uniform(0, DEPTH, 40), np.full(40, 2.2)])
    slab = np.column_stack([rng.uniform(0.5, 2.5, 800), rng.uniform(-1.2, 0, 800), np.full(800, 2.8)])
    below = np.vstack([head, slab]) + rng.normal(0, SIGMA, (840, 3))
    points = points[points[:, 2] < 2.8]
    down = np.tile([0.0, 0.0, -1.0], (len(below), 1))
    (door_found,) = [r for r in find_recesses(WALL, points, SIGMA, (below, down)) if r.depth > 0]
    assert abs(door_found.box[1, 1] - 2.2) < 0.08, door_found.box


def _scatter(rng, corners: np.ndarray, density: float) -> np.ndarray:
    low, high = corners.min(axis=0), corners.max(axis=0)
    points = rng.uniform(low, high, (rng.poisson(density * np.prod(high - low)), 2))
    return points[shapely.contains_xy(shapely.Polygon(corners), points[:, 0], points[:, 1])]


def test_a_spike_over_a_thin_scatter_is_dropped_and_a_real_wing_kept():
    rng = np.random.default_rng(0)
    wall = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 12.0], [0.0, 12.0]])
    # a balcony side face's noise tail: 15 points per square metre against the wall's 250
    spike = np.array([[10.0, 2.8], [10.9, 4.0], [10.0, 4.2]])
    points = np.vstack([_scatter(rng, wall, 250.0), _scatter(rng, spike, 15.0)])
    with_spike = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 2.8], [10.9, 4.0], [10.0, 4.2], [10.0, 12.0], [0.0, 12.0]])
    kept = without_sparse_spikes(with_spike, points, 0.86)
    assert len(kept) == 4 and np.abs(kept[:, 0] - 5).max() <= 5 + 1e-9
    assert len(refine_edges(with_spike, points, 0.86)) == 4
    # an L-shaped wall sampled evenly keeps its wing: its corners' triangles hold the wall's density
    ell = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 4.0], [4.0, 4.0], [4.0, 12.0], [0.0, 12.0]])
    points = _scatter(rng, ell, 250.0)
    assert np.array_equal(without_sparse_spikes(ell, points, 0.86), ell)
