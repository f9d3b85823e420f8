"""Thin plates: segments that hold both faces of a slab or parapet thinner than the RANSAC band.

Their points face both ways (by their oriented normals), and each side's mean offset is known to
sigma / sqrt(n), so the thickness shows although the two faces are not apart in position (the
reasoning is in :mod:`snapwright.recon.protrusions`, which models the plates as boxes; phase 1's
small faces use the same test to give a plate's polygon its normals' axis).
"""

from __future__ import annotations

import numpy as np
from scipy.stats import norm

from snapwright.model import Plane

PLATE_SHARE = 0.2           # the fewer-facing side of a plate holds at least this share of its points
PLATE_LEVEL = 0.01          # false plates expected over all segments of a cloud (Bonferroni level)


def thin_plates(planes: list[Plane], members: list[np.ndarray], points: np.ndarray,
                normals: np.ndarray | None) -> dict[int, np.ndarray]:
    """Segment index -> its points' indices, for the segments that hold both faces of a thin plate."""
    if normals is None or not planes:
        return {}
    bound = norm.isf(PLATE_LEVEL / len(planes))
    return {segment: index for segment, (plane, index) in enumerate(zip(planes, members))
            if two_sided(points[index], normals[index], plane.normal, bound)}


def two_sided(points: np.ndarray, normals: np.ndarray, direction: np.ndarray, bound: float) -> bool:
    """Whether ``points`` are both faces of a plate across ``direction``: each side (by the way
    the normals face) holds ``PLATE_SHARE`` of them, the outer's mean offset beyond the inner's
    by more than ``bound`` standard errors."""
    outward = normals @ direction > 0
    count = int(outward.sum())
    if min(count, len(points) - count) < max(PLATE_SHARE * len(points), 2):
        return False
    offsets = points @ direction
    out, inn = offsets[outward], offsets[~outward]
    error = np.sqrt(out.var() / len(out) + inn.var() / len(inn))
    return bool(error > 0 and (out.mean() - inn.mean()) / error > bound)
