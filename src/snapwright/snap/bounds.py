"""How far the snap may move a polygon placed from photos (beyond thesis 5.5).

A polygon sketched on photos is known as well as its corners are in the images
(:mod:`snapwright.photo.accuracy`); E_ref (5.5.2) holds only a polygon's plane, and the closing
pass pulls matched elements together whatever the other terms say. So a match is refused when
closing it would move an element of such a polygon further than BOUND_SIGMAS standard deviations
of its placement along the move: the whole gap is counted against it, as if the partner held
still, and against both when both are placed from photos.
"""

from __future__ import annotations

import numpy as np

from snapwright.snap.search import Matches
from snapwright.snap.soup import Soup

BOUND_SIGMAS = 3.0


def match_gaps(soup: Soup, positions: np.ndarray, matches: Matches) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(K, 3) the move that closes each vv, ve and vf match, from its vertex to its partner."""
    a, b = matches.vv[:, 0], matches.vv[:, 1]
    vv = positions[b] - positions[a]
    v, e = matches.ve[:, 0], matches.ve[:, 1]
    start, end = positions[e], positions[soup.succ[e]]
    along = end - start
    t = np.clip(np.einsum("ij,ij->i", positions[v] - start, along)
                / np.maximum(np.einsum("ij,ij->i", along, along), 1e-300), 0.0, 1.0)
    ve = start + t[:, None] * along - positions[v]
    v, face = matches.vf[:, 0], matches.vf[:, 1]
    normals = soup.normals()[face]
    depth = soup.offsets()[face] - np.einsum("ij,ij->i", normals, positions[v])
    return vv, ve, depth[:, None] * normals


def within_bounds(soup: Soup, matches: Matches, positions: np.ndarray) -> tuple[Matches, int]:
    """The matches whose closing keeps every polygon placed from photos within its bound, and how
    many were refused."""
    if soup.information is None:
        return matches, 0
    limit = BOUND_SIGMAS ** 2
    kept = []
    for rows, gap, polygons in zip((matches.vv, matches.ve, matches.vf), match_gaps(soup, positions, matches),
                                   matches.row_polygons(soup)):
        # squared Mahalanobis length of the move for the polygon on either side
        reach = np.einsum("ki,kpij,kj->kp", gap, soup.information[polygons], gap)
        kept.append(rows[(reach <= limit).all(axis=1)])
    refused = sum(len(rows) for rows in (matches.vv, matches.ve, matches.vf)) - sum(len(k) for k in kept)
    return Matches(*kept, matches.ee), refused
