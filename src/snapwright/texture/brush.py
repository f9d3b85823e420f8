"""Texture brushing (thesis 6.6.2, Figure 6.7): the texels under a stroke take their colour from
a shot the user picks, where that shot sees them; the texture is then blended again."""

from __future__ import annotations

import cv2
import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.texture.grid import SHIFT, TexelGrid

OFF_PLANE = 5          # texels a stroke may lie off the polygon's plane beyond its radius


def stroke_texels(grid: TexelGrid, plane: tuple[np.ndarray, float], points: np.ndarray, radius: float,
                  source: str = "points") -> np.ndarray:
    """(height, width) bool: texels within ``radius`` metres of the stroke (N, 3) world points
    (a polyline; one point is a dab), measured in the polygon's plane."""
    normal, offset = plane
    off = np.abs(points @ normal - offset).max()
    if off > radius + OFF_PLANE / grid.texels_per_metre:
        raise SnapwrightError(f"lies {off:.3g} m off the polygon's plane (radius {radius:.3g} m)", source)
    xy = np.round((grid.to_texels(points) - 0.5) * (1 << SHIFT)).astype(np.int64)
    limit = 1 << 28                          # OpenCV's drawing takes int32 coordinates
    if np.abs(xy).max() >= limit:
        raise SnapwrightError("lies far outside the polygon", source)
    xy = xy.astype(np.int32)
    size = max(1, int(round(radius * grid.texels_per_metre * (1 << SHIFT))))
    mask = np.zeros((grid.height, grid.width), np.uint8)
    for a, b in zip(xy[:-1], xy[1:]):
        cv2.line(mask, tuple(map(int, a)), tuple(map(int, b)), 1,
                 thickness=max(1, 2 * size >> SHIFT), lineType=cv2.LINE_8, shift=SHIFT)
    for point in xy:
        cv2.circle(mask, tuple(map(int, point)), size, 1, thickness=-1, lineType=cv2.LINE_8, shift=SHIFT)
    return mask.astype(bool)


def repaint(mask: np.ndarray, stroke: np.ndarray, seen: np.ndarray, shot: int) -> tuple[np.ndarray, int, int]:
    """The source mask with the stroke's texels that ``shot`` sees set to it; with the count of
    texels painted and of those the shot cannot see (they keep their source)."""
    painted = stroke & seen
    out = mask.copy()
    out[painted] = shot
    return out, int(painted.sum()), int((stroke & ~seen).sum())
