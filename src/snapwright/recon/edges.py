"""Edge positions from the points, not from the outline: removes the alpha shape's outward bias.

The outline of a noisy scan runs through its outermost points, so it lies about
a noise deviation outside the true edge.  Noise moves points but keeps their
number: with interior density rho (points per unit width across the edge, per
unit length along it), the count of points beyond a line at s0 inside the edge
is rho (e - s0), whatever the noise, as long as s0 is a few deviations inside.
So e = s0 + count / rho, measured on the raw points near each edge, over the pieces of the
edge that an occlusion hole leaves alone (a hole reaching into one band more than the other there
would move the edge).

Before that, a corner standing out as a spike over far fewer points than the rest of the
polygon goes: the alpha shape joins a thin scatter of another surface's points to a segment
(the noise tail of a balcony's side face 0.7 m from a wall, within the RANSAC band of it) and
straightening gives the scatter a corner of its own.
"""

from __future__ import annotations

import numpy as np
import shapely

SPIKE_DENSITY = 0.25   # a corner's triangle holding less than this share of the polygon's density is a spike,
SPIKE_SHARE = 0.05     # when it covers at most this share of the polygon's area
HOLE_SHARE = 0.25      # a piece of an edge whose bands hold under this share of the fullest piece's
                       # points is in an occlusion hole (a piece holds some 10 or more points)


def refine_edges(corners: np.ndarray, points: np.ndarray, band: float) -> np.ndarray:
    """Corners (k, 2) of a counter-clockwise polygon with every edge moved to its mass-balanced position.

    ``points`` (N, 2) are the raw points of the component; ``band`` is how far
    across an edge points are used (the straightening's d_max).
    """
    corners = without_sparse_spikes(corners, points, band)
    count = len(corners)
    shifted = []
    for i in range(count):
        a, b = corners[i], corners[(i + 1) % count]
        length = np.linalg.norm(b - a)
        if length < band:
            shifted.append((a, (b - a) / max(length, 1e-12), 0.0))
            continue
        along = (b - a) / length
        outward = np.array([along[1], -along[0]])
        rel = points - a
        t, s = rel @ along, rel @ outward
        # the middle of the edge in pieces about a band long; a piece whose bands hold far fewer
        # points than the fullest is where an occlusion hole reaches the edge, and takes no part
        pieces = max(1, int(0.7 * length / band))
        piece = np.floor((t / length - 0.15) / 0.7 * pieces).astype(np.int64)
        middle = (piece >= 0) & (piece < pieces)
        inner = np.bincount(piece[middle & (s > -band) & (s <= -band / 2)], minlength=pieces)
        near = np.bincount(piece[middle & (s > -band / 2) & (s < band)], minlength=pieces)
        whole = (inner >= HOLE_SHARE * inner.max()) & (near >= HOLE_SHARE * near.max())
        span = 0.7 * length * whole.sum() / pieces
        if inner[whole].sum() < 10:
            shifted.append((a, along, 0.0))
            continue
        density = inner[whole].sum() / (span * band / 2)          # points per unit area inside
        edge = -band / 2 + near[whole].sum() / (density * span)   # mass balance
        shifted.append((a + edge * outward, along, edge))
    result = []
    for i in range(count):
        (pa, da, _), (pb, db, _) = shifted[i - 1], shifted[i]
        cross = da[0] * db[1] - da[1] * db[0]
        if abs(cross) < 1e-6:               # collinear neighbours: move the corner with its edge
            across = np.array([db[1], -db[0]])
            result.append(corners[i] + ((pb - corners[i]) @ across) * across)
            continue
        s = ((pb - pa)[0] * db[1] - (pb - pa)[1] * db[0]) / cross
        result.append(pa + s * da)
    refined = np.array(result)
    # a refinement that moves a corner by more than the band is not trusted
    moved = np.linalg.norm(refined - corners, axis=1)
    return np.where((moved <= band)[:, None], refined, corners)


def without_sparse_spikes(corners: np.ndarray, points: np.ndarray, d_max: float) -> np.ndarray:
    """Counter-clockwise ``corners`` (k, 2) less the convex corners standing d_max / 2 or more
    out of their neighbours' chord whose triangle with them, a small part of the polygon
    (``SPIKE_SHARE``), holds points (N, 2) at under ``SPIKE_DENSITY`` of the polygon's density;
    a spike's neighbours left within d_max / 3 of their own neighbours' chord (straightening's
    tolerance) go with it."""
    while len(corners) > 3:
        before, after = np.roll(corners, 1, axis=0), np.roll(corners, -1, axis=0)
        a, b = corners - before, after - corners
        # only convex corners standing out are tried: shapely's work below is per candidate
        tried = np.flatnonzero((a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] > 0) & (_heights(corners) >= d_max / 2))
        polygon = shapely.Polygon(corners)
        if not len(tried) or polygon.area <= 0:
            break
        inside = shapely.contains_xy(polygon, points[:, 0], points[:, 1])
        if not inside.any():
            break
        density = inside.sum() / polygon.area
        triangles = shapely.polygons(np.stack([before[tried], corners[tried], after[tried]], axis=1))
        # the triangle's part inside the polygon (another stretch of the outline may cut into it)
        area = shapely.area(shapely.intersection(triangles, polygon))
        held = points[inside]
        counts = np.array([shapely.contains_xy(t, held[:, 0], held[:, 1]).sum() for t in triangles])
        # a small part of the polygon only: an unevenly scanned face (an airborne roof) may hold
        # a fraction of its density over a large part of itself, and that part is its own
        chosen = (area > 0) & (area <= SPIKE_SHARE * polygon.area) & (counts < SPIKE_DENSITY * density * area)
        sparse, counts, area = tried[chosen], counts[chosen], area[chosen]
        fewer = [k for k in sparse[np.argsort(counts / area)]
                 if shapely.Polygon(np.delete(corners, k, axis=0)).is_valid]
        if not fewer:
            break
        k = fewer[0]
        corners = np.delete(corners, k, axis=0)
        # its neighbours, now at k - 1 and k: the later first, so that the earlier keeps its index
        for j in sorted({k % len(corners), (k - 1) % len(corners)}, reverse=True):
            if len(corners) > 3 and _heights(corners)[j] < d_max / 3 and \
                    shapely.Polygon(np.delete(corners, j, axis=0)).is_valid:
                corners = np.delete(corners, j, axis=0)
    return corners


def _heights(corners: np.ndarray) -> np.ndarray:
    """Each corner's distance from the chord between its two neighbours."""
    before, after = np.roll(corners, 1, axis=0), np.roll(corners, -1, axis=0)
    chord, rel = after - before, corners - before
    return np.abs(chord[:, 0] * rel[:, 1] - chord[:, 1] * rel[:, 0]) / np.maximum(np.linalg.norm(chord, axis=1), 1e-12)

