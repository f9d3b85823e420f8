"""Triangulation helpers of snapwright.geometry: conforming pieces, no T-junctions, no hangs."""

from __future__ import annotations

from collections import Counter

import numpy as np

from snapwright.geometry import _split_at_collinear_vertices, conforming_triangles, weld
from snapwright.io import PolygonMesh


def test_hole_edges_in_line_with_the_outline_leave_no_t_junction():
    # a wall with two window holes whose sills lie on one line through an outline vertex's height
    outline = [(0, 0), (10, 0), (10, 2), (10, 6), (0, 6), (0, 2)]
    holes = [[(2, 2), (2, 4), (4, 4), (4, 2)], [(6, 2), (6, 4), (8, 4), (8, 2)]]
    flat = np.array(outline + holes[0] + holes[1], dtype=np.float64)
    triangles = conforming_triangles(flat, [6, 10, 14])
    u, v = flat[triangles[:, 1]] - flat[triangles[:, 0]], flat[triangles[:, 2]] - flat[triangles[:, 0]]
    area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
    assert abs(area.sum() - (60 - 8)) < 1e-9 and (area > 0).all()
    # every inner side is used by two triangles, every ring side once: no vertex sits inside a side
    counts = Counter(tuple(sorted((int(t[k]), int(t[(k + 1) % 3])))) for t in triangles for k in range(3))
    ring_sides = {tuple(sorted((start + i, start + (i + 1) % size))) for start, size in ((0, 6), (6, 4), (10, 4))
                  for i in range(size)}
    assert ring_sides <= set(counts)
    for edge, count in counts.items():
        assert count == (1 if edge in ring_sides else 2), edge


def test_degenerate_pieces_are_dropped_not_split_forever():
    # a zero-area piece with a repeated corner and a vertex on its side (two storeys' hole edges in line)
    flat = np.array([(0, 0), (4, 0), (2, 0), (1, 3)], dtype=np.float64)
    kept = _split_at_collinear_vertices([[0, 1, 0], [0, 2, 1], [0, 1, 3]], flat)
    assert sorted(map(sorted, kept)) == [[0, 2, 3], [1, 2, 3]]


def test_weld_merges_only_the_vertices_it_is_given():
    # two triangles whose corners 1 ~ 3 and 2 ~ 4 lie 1 mm apart
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1.001, 0, 0], [0, 1.001, 0], [1, 1, 0]], dtype=float)
    mesh = PolygonMesh(vertices, [np.array([0, 1, 2]), np.array([3, 5, 4])])
    assert len(weld(mesh, 0.01).vertices) == 4
    partly = weld(mesh, 0.01, among=np.array([1, 3, 5]))
    assert len(partly.vertices) == 5 and set(partly.faces[1].tolist()) & set(partly.faces[0].tolist()) == {1}
