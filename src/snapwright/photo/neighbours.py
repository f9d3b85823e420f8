"""Shot neighbourhoods: for every shot the shots nearest to it by position and view direction,
where the editor moves next and where suggestions are made (thesis ch. 6).

The distance between shots i and j is |C_i - C_j| / s + angle(d_i, d_j) / 30°, with s the median
distance of a shot to its nearest other shot (so the measure does not depend on the network's
unit) and d the viewing directions; shots looking more than 90° apart are never neighbours.
"""

from __future__ import annotations

import numpy as np

from snapwright.photo.network import Network

ANGLE_SCALE = np.radians(30.0)
MAX_ANGLE = np.radians(90.0)


def shot_neighbours(network: Network, k: int = 8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ids (S,), neighbours (S, k) shot ids or -1, distances (S, k) float, inf where none), nearest
    first, for the shots in id order."""
    ids = np.array(sorted(network.shots), dtype=np.int64)
    k = max(0, min(k, len(ids) - 1))
    if len(ids) == 0 or k == 0:
        return ids, np.full((len(ids), k), -1, dtype=np.int64), np.full((len(ids), k), np.inf)
    centres = np.array([network.shots[i].center for i in ids])
    directions = np.array([network.shots[i].direction for i in ids])
    gaps = np.linalg.norm(centres[:, None] - centres[None], axis=2)
    np.fill_diagonal(gaps, np.inf)
    spacing = float(np.median(gaps.min(axis=1)))
    spacing = spacing if spacing > 0 else 1.0
    angles = np.arccos(np.clip(directions @ directions.T, -1.0, 1.0))
    distance = gaps / spacing + angles / ANGLE_SCALE
    distance[angles > MAX_ANGLE] = np.inf
    order = np.argsort(distance, axis=1, kind="stable")[:, :k]
    nearest = np.take_along_axis(distance, order, axis=1)
    neighbours = np.where(np.isfinite(nearest), ids[order], -1)
    return ids, neighbours, nearest
