"""Packing per-polygon textures into atlas images for export (OBJ + MTL, glTF).

A shelf packer: textures sorted by height fill rows left to right; a row that does not fit
starts the next atlas. Each texture keeps a gutter of GUTTER texels, its own edge texels
repeated, so that filtering and mip-mapping at a polygon's edge never read a neighbour. A
texture larger than an atlas is shrunk to fit (INTER_AREA) rather than split.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

GUTTER = 2
MAX_SIDE = 4096          # pixels: what every glTF viewer and GPU takes


@dataclass
class Placement:
    atlas: int
    x: int                # the texture's texel (0, 0) corner in the atlas, gutter excluded
    y: int
    scale: float          # atlas pixels per texel (1 unless shrunk to fit)


@dataclass
class Atlases:
    images: list[np.ndarray]            # (H, W, 3) uint8 RGB
    placements: dict[int, Placement]    # key -> where its texture went

    def uv(self, key: int, texels: np.ndarray) -> np.ndarray:
        """(N, 2) glTF UVs (0..1, v down from the top row) of (N, 2) continuous texel coordinates
        of texture ``key`` (texel (i, j) spans [i, i + 1) x [j, j + 1))."""
        place = self.placements[key]
        height, width = self.images[place.atlas].shape[:2]
        return np.column_stack([(place.x + texels[:, 0] * place.scale) / width,
                                (place.y + texels[:, 1] * place.scale) / height])


def pack(textures: dict[int, np.ndarray], max_side: int = MAX_SIDE) -> Atlases:
    """Atlases holding every (H, W, 3) uint8 texture of ``textures`` (by key)."""
    fitted = {}
    for key, image in textures.items():
        h, w = image.shape[:2]
        scale = min(1.0, (max_side - 2 * GUTTER) / max(h, w))
        if scale < 1.0:
            size = (max(1, int(w * scale)), max(1, int(h * scale)))
            image = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
            scale = size[0] / w
        fitted[key] = (cv2.copyMakeBorder(image, GUTTER, GUTTER, GUTTER, GUTTER, cv2.BORDER_REPLICATE), scale)
    order = sorted(fitted, key=lambda k: (-fitted[k][0].shape[0], -fitted[k][0].shape[1], k))
    placements: dict[int, Placement] = {}
    sheets: list[list[tuple[int, int, int]]] = []         # per atlas: (key, x, y) of padded images
    x = y = row = 0
    for key in order:
        h, w = fitted[key][0].shape[:2]
        if not sheets or x + w > max_side:
            x, y, row = 0, y + row, 0
        if not sheets or y + h > max_side:
            sheets.append([])
            x = y = row = 0
        sheets[-1].append((key, x, y))
        placements[key] = Placement(len(sheets) - 1, x + GUTTER, y + GUTTER, fitted[key][1])
        x += w
        row = max(row, h)
    images = []
    for sheet in sheets:
        width = max(x + fitted[k][0].shape[1] for k, x, _ in sheet)
        height = max(y + fitted[k][0].shape[0] for k, _, y in sheet)
        atlas = np.zeros((height, width, 3), np.uint8)
        for key, x, y in sheet:
            image = fitted[key][0]
            atlas[y:y + image.shape[0], x:x + image.shape[1]] = image
        images.append(atlas)
    return Atlases(images, placements)
