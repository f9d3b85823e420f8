"""Edge positions from the points, not from the outline: removes the alpha shape's outward bias.

The outline of a noisy scan runs through its outermost points, so it lies about
a noise deviation outside the true edge.  Noise moves points but keeps their
number: with interior density rho (points per unit width across the edge, per
unit length along it), the count of points beyond a line at s0 inside the edge
is rho (e - s0), whatever the noise, as long as s0 is a few deviations inside.
So e = s0 + count / rho, measured on the raw points near each edge.
"""

from __future__ import annotations

import numpy as np


def refine_edges(corners: np.ndarray, points: np.ndarray, band: float) -> np.ndarray:
    """Corners (k, 2) of a counter-clockwise polygon with every edge moved to its mass-balanced position.

    ``points`` (N, 2) are the raw points of the component; ``band`` is how far
    across an edge points are used (the straightening's d_max).
    """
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
        middle = (t > 0.15 * length) & (t < 0.85 * length)
        inner = middle & (s > -band) & (s <= -band / 2)
        near = middle & (s > -band / 2) & (s < band)
        span = 0.7 * length
        if inner.sum() < 10:
            shifted.append((a, along, 0.0))
            continue
        density = inner.sum() / (span * band / 2)          # points per unit area inside
        edge = -band / 2 + near.sum() / (density * span)   # mass balance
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
