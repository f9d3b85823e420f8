"""The best shot per texel (thesis 6.6.2, after Musialski et al.) and the source mask's colours.

Score of a shot for a texel: the texel's projected area in the shot's pixels,
f_x f_y (n . c - d) / (z^3 t^2) for a pinhole shot with focal lengths f, centre c, the texel's
camera depth z, its plane n . x = d and t texels per metre. It grows as the view gets closer and
more head-on, which is what angle and distance are for; among the shots that see the texel (see
:mod:`snapwright.texture.visibility`), the largest wins.
"""

from __future__ import annotations

import colorsys

import numpy as np

from snapwright.photo.network import Shot
from snapwright.texture.grid import TexelGrid

NO_SOURCE = -1


def projected_area(grid: TexelGrid, plane: tuple[np.ndarray, float], shot: Shot) -> np.ndarray:
    """(height, width) float32 pixels per texel of the pinhole ``shot`` (see the module docstring)."""
    normal, offset = plane
    K = shot.camera.K
    distance = float(normal @ shot.center - offset)
    depth = grid.plane_field(shot.R[2], float(shot.t[2]))
    np.maximum(depth, np.float32(1e-6), out=depth)
    scale = np.float32(K[0, 0] * K[1, 1] * distance / grid.texels_per_metre ** 2)
    return scale / (depth * depth * depth)


class BestView:
    """A running choice of the best shot per texel: offer each shot's visibility in turn."""

    def __init__(self, grid: TexelGrid, plane: tuple[np.ndarray, float], inside: np.ndarray) -> None:
        self.grid, self.plane, self.inside = grid, plane, inside
        self.score = np.zeros((grid.height, grid.width), np.float32)
        self.source = np.full((grid.height, grid.width), NO_SOURCE, np.int16)

    def offer(self, shot: Shot, seen: np.ndarray) -> None:
        area = projected_area(self.grid, self.plane, shot)
        better = seen & self.inside & (area > self.score)
        self.score[better] = area[better]
        self.source[better] = shot.id


def ranked_sources(source: np.ndarray, seen_counts: dict[int, int]) -> list[int]:
    """Shot ids that see a polygon, best first: by texels won, then by texels seen."""
    ids, won = np.unique(source[source >= 0], return_counts=True)
    wins = dict(zip(ids.tolist(), won.tolist()))
    return sorted(seen_counts, key=lambda s: (-wins.get(s, 0), -seen_counts[s], s))


def shot_colour(shot_id: int) -> tuple[int, int, int]:
    """A fixed, well-spread RGB colour per shot id (golden-ratio hues, two lightness bands)."""
    hue = (shot_id * 0.618033988749895) % 1.0
    light = 0.5 if shot_id % 2 == 0 else 0.62
    r, g, b = colorsys.hls_to_rgb(hue, light, 0.85)
    return int(round(r * 255)), int(round(g * 255)), int(round(b * 255))


def false_colour(source: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB of a source mask: each shot's colour, black where no shot is the source."""
    out = np.zeros(source.shape + (3,), np.uint8)
    for shot_id in np.unique(source[source >= 0]).tolist():
        out[source == shot_id] = shot_colour(int(shot_id))
    return out
