"""Cast shadows of the model in texture space, and their compensation (issue 11: textures free
of the light they were photographed in).

A texel is in cast shadow for a photo when the model hides the photo's sun from it: the
model's other polygons projected along the sun direction onto the texel's plane (see
:func:`snapwright.texture.visibility.projected_occluders`). Under a directional sun, a plane's
shadowed texels get ambient light only and its lit ones ambient plus the same sun term, so the
lit-to-shadowed ratio is one number per plane orientation, photo and channel. It is estimated
from the photo itself as the ratio of the medians of lit and shadowed texels in a band along the
shadow's edge (where both sides show the same kind of surface), the few texels right at the edge
left out (see :func:`snapwright.texture.texturing` for how polygons facing the same way share it).
"""

from __future__ import annotations

import cv2
import numpy as np

from snapwright.texture.grid import TexelGrid
from snapwright.texture.visibility import Occluders, projected_occluders

BAND = 12            # texels on each side of the shadow's edge that estimate the ratio
EDGE = 2             # texels right at the edge left out (resampling blurs across it)
MIN_TEXELS = 30      # on each side, for a ratio
MAX_RATIO = 8.0


def cast_shadow(grid: TexelGrid, plane: tuple[np.ndarray, float], occluders: Occluders,
                sun: np.ndarray, own: int | None) -> np.ndarray | None:
    """(height, width) bool texels in the model's cast shadow, or None where the plane faces away
    from the sun (no direct light at all, so nothing to compensate)."""
    normal, _ = plane
    if float(normal @ sun) <= 1e-6:
        return None
    return projected_occluders(grid, plane, occluders, np.r_[sun, 0.0], own)


def grown(mask: np.ndarray, size: int) -> np.ndarray:
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (2 * size + 1, 2 * size + 1))
    return cv2.dilate(mask.astype(np.uint8), kernel) > 0


def edge_bands(shadow: np.ndarray, inside: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lit, shadowed) bool texels within BAND of the shadow's edge, EDGE texels off it."""
    shadow = shadow & inside
    lit = inside & ~shadow
    near_shadow, near_lit = grown(shadow, BAND), grown(lit, BAND)
    lit_band = lit & near_shadow & ~grown(shadow, EDGE)
    shadow_band = shadow & near_lit & ~grown(lit, EDGE)
    return lit_band, shadow_band


def lit_to_shadowed(lit: np.ndarray, shadowed: np.ndarray) -> np.ndarray | None:
    """(C,) ratio of the channel medians of (N, C) lit and (M, C) shadowed colours, or None
    when either side has too few texels, the shadowed side is black, or it is not darker (a
    shadow cannot brighten: the surface's pattern fooled the medians)."""
    if len(lit) < MIN_TEXELS or len(shadowed) < MIN_TEXELS:
        return None
    low = np.median(shadowed, axis=0)
    if np.any(low <= 1.0 / 255):
        return None
    ratio = np.median(lit, axis=0) / low
    if np.any(ratio < 1.0) or np.any(ratio > MAX_RATIO):
        return None
    return ratio.astype(np.float32)
