"""The reveals that cross an edge's end (a side's sill and head) place it too (issue 4: the dormer's
window, on a small sparsely scanned wall, came out 0.05 m narrow at its right side)."""

from __future__ import annotations

import numpy as np

from door_scene import DOOR, SIGMA, WALL, door_scene

from snapwright.recon.recesses import Edge, best_trial, find_recesses


def test_the_crossing_ends_alone_place_an_edge_where_their_points_end():
    # points spread evenly from 0.3 up to a right edge at 1.0, blurred by the noise: the edge
    # their likelihood puts is unbiased (mean within three standard errors of the mean) and
    # scatters as its curvature says
    sigma, edge_at, found, errors = 0.08, 1.0, [], []
    rng = np.random.default_rng(0)
    for _ in range(200):
        ends = rng.uniform(0.3, edge_at, 40) + rng.normal(0, sigma, 40)
        ends = ends[(ends > 0.3) & (ends < edge_at + 0.4)]      # taken from a window, as _edge does
        edge = Edge(np.zeros(0), np.zeros(0), 0.1, -1.0, sigma, edge_at, ends=ends, window=(0.3, edge_at + 0.4))
        edge.position = best_trial(edge.cost, np.arange(edge_at - 0.3, edge_at + 0.3, sigma / 8))
        found.append(edge.position)
        errors.append(edge.standard_error())
    found = np.array(found)
    assert abs(found.mean() - edge_at) < 3 * found.std() / np.sqrt(len(found))
    assert 0.7 < found.std() / np.median(errors) < 1.3


def test_a_recessed_doors_sill_and_head_are_placed_closer_with_its_sides_reveals():
    # the side reveals run from sill to head: with their ends, the sills and heads of 24 scans
    # are within 0.03 m rms (their blurred steps and own reveals alone: 0.032 m)
    errors = []
    for seed in range(24):
        points, across = door_scene(seed, [], (0.0, 0.0, 0.0, 0.0))
        (door,) = [r for r in find_recesses(WALL, points, SIGMA, across) if r.depth > 0]
        errors += [door.box[0, 1] - DOOR[1], door.box[1, 1] - DOOR[3]]
    assert np.sqrt(np.mean(np.square(errors))) < 0.03, errors
