"""Colours of texels from a photo: each texel centre projected through the shot's own camera
(lens distortion included) and read bilinearly from the photo as it was taken (cv2.remap), so a
texel is resampled once, not after an undistorted copy of the photo."""

from __future__ import annotations

import cv2
import numpy as np

from snapwright.photo.network import Shot
from snapwright.photo.undistort import read_image
from snapwright.texture.grid import TexelGrid

ROW = 1024           # remap takes maps under 32767 per side: texels go in rows of this many
CHUNK = ROW * ROW    # texels per remap call


def load_photo(shot: Shot) -> np.ndarray:
    """The shot's photo as (H, W, 3) uint8 RGB."""
    image = read_image(shot)
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB) if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2RGB)


def texel_pixels(grid: TexelGrid, flat: np.ndarray, shot: Shot) -> np.ndarray:
    """(N, 2) float32 pixels of the shot (distortion included) of the texel centres ``flat``.

    A texel's camera coordinates are affine in its column and row, so they are formed from three
    vectors relative to the camera, in float32, without the texels' world positions (which may
    be georeferenced, far from the origin)."""
    j, i = np.divmod(np.asarray(flat, dtype=np.int64), grid.width)
    step = 1.0 / grid.texels_per_metre
    base = shot.R @ (grid.origin + 0.5 * step * (grid.u + grid.v)) + shot.t
    along, down = (shot.R @ grid.u) * step, (shot.R @ grid.v) * step
    camera = (i.astype(np.float32)[:, None] * along.astype(np.float32)
              + j.astype(np.float32)[:, None] * down.astype(np.float32) + base.astype(np.float32))
    xy = camera[:, :2] / camera[:, 2:3]
    return shot.camera.pixels(shot.camera.distort(xy)).astype(np.float32)


def sample_texels(photo: np.ndarray, shot: Shot, grid: TexelGrid, flat: np.ndarray) -> np.ndarray:
    """(N, 3) float32 RGB in [0, 1] of the photo at the texel centres ``flat`` of ``grid``."""
    out = np.empty((len(flat), 3), np.float32)
    for start in range(0, len(flat), CHUNK):
        pixels = texel_pixels(grid, flat[start:start + CHUNK], shot)
        count = len(pixels)
        rows = -(-count // ROW)
        maps = np.zeros((2, rows * ROW), np.float32)
        maps[:, :count] = pixels.T - 0.5          # COLMAP's pixel centres sit at +0.5, OpenCV's at 0
        colour = cv2.remap(photo, maps[0].reshape(rows, ROW), maps[1].reshape(rows, ROW), cv2.INTER_LINEAR,
                           borderMode=cv2.BORDER_REPLICATE)
        out[start:start + count] = colour.reshape(-1, 3)[:count].astype(np.float32) / 255.0
    return out
