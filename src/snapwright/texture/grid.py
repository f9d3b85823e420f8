"""The texel grid of one polygon: a raster on the polygon's plane.

Texel (i, j) (column i, row j, row 0 first) has its centre at origin + (i + 0.5) / t * u +
(j + 0.5) / t * v, with ``t`` texels per metre. ``u`` is the plane frame's horizontal axis and
``v`` points down the plane (minus the frame's v), so the image reads upright from the front.
One texel of padding around the polygon's bounding box lets renderers filter at its edges.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from snapwright.errors import SnapwrightError

PAD = 1            # texels around the polygon's bounding box
SHIFT = 4          # fractional bits of the polygon rasterizer (1/16 texel)


@dataclass(frozen=True)
class TexelGrid:
    origin: np.ndarray        # (3,) world corner of texel (0, 0)
    u: np.ndarray             # (3,) unit vector along columns
    v: np.ndarray             # (3,) unit vector along rows
    texels_per_metre: float
    width: int
    height: int

    @property
    def normal(self) -> np.ndarray:
        """The plane's normal the grid was made for (u x v is its opposite: v points down)."""
        return -np.cross(self.u, self.v)

    @property
    def size(self) -> int:
        return self.width * self.height

    @staticmethod
    def of_polygon(rings: list[np.ndarray], plane, texels_per_metre: float) -> "TexelGrid":
        """The grid covering 3D ``rings`` (outline first) on ``plane`` (a model Plane)."""
        flat = plane.to_2d(rings[0])
        low, high = flat.min(axis=0), flat.max(axis=0)
        t = float(texels_per_metre)
        width = int(np.ceil((high[0] - low[0]) * t)) + 2 * PAD
        height = int(np.ceil((high[1] - low[1]) * t)) + 2 * PAD
        corner = plane.to_3d(np.array([[low[0] - PAD / t, high[1] + PAD / t]]))[0]
        return TexelGrid(corner, plane.u.copy(), -plane.v, t, width, height)

    @staticmethod
    def of_record(record: dict) -> "TexelGrid":
        return TexelGrid(np.array(record["origin"], dtype=np.float64), np.array(record["u"], dtype=np.float64),
                         np.array(record["v"], dtype=np.float64), float(record["texels_per_metre"]),
                         int(record["width"]), int(record["height"]))

    def fields(self) -> dict:
        """The grid's part of a texture record."""
        return {"origin": self.origin.tolist(), "u": self.u.tolist(), "v": self.v.tolist(),
                "texels_per_metre": self.texels_per_metre, "width": self.width, "height": self.height}

    def to_texels(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) continuous texel coordinates (x along columns, y along rows; texel (i, j) spans
        [i, i + 1) x [j, j + 1)) of (N, 3) points projected onto the plane."""
        local = np.asarray(points, dtype=np.float64).reshape(-1, 3) - self.origin
        return np.column_stack([local @ self.u, local @ self.v]) * self.texels_per_metre

    def centres(self, flat: np.ndarray) -> np.ndarray:
        """(N, 3) world centres of the texels with flat (row-major) indices ``flat``."""
        j, i = np.divmod(np.asarray(flat, dtype=np.int64), self.width)
        step = 1.0 / self.texels_per_metre
        return self.origin + ((i + 0.5) * step)[:, None] * self.u + ((j + 0.5) * step)[:, None] * self.v

    def affine(self, vector: np.ndarray, constant: float) -> tuple[float, float, float]:
        """Coefficients (a, b, c) with vector . centre(i, j) + constant = a i + b j + c."""
        step = 1.0 / self.texels_per_metre
        a, b = float(vector @ self.u) * step, float(vector @ self.v) * step
        return a, b, float(vector @ self.origin + constant) + 0.5 * (a + b)

    def plane_field(self, vector: np.ndarray, constant: float) -> np.ndarray:
        """(height, width) float32 of vector . centre + constant over every texel."""
        a, b, c = self.affine(vector, constant)
        return (np.arange(self.height, dtype=np.float32)[:, None] * np.float32(b)
                + (np.arange(self.width, dtype=np.float32) * np.float32(a) + np.float32(c))[None, :])

    def rectangle(self) -> np.ndarray:
        """(4, 3) world corners of the grid."""
        w, h = self.width / self.texels_per_metre, self.height / self.texels_per_metre
        return np.array([self.origin, self.origin + w * self.u, self.origin + w * self.u + h * self.v,
                         self.origin + h * self.v])

    def rasterize(self, rings: list[np.ndarray]) -> np.ndarray:
        """(height, width) uint8 mask of the region of (k, 2) texel-coordinate ``rings``."""
        return rasterize(np.zeros((self.height, self.width), np.uint8), rings)

    def inside(self, rings: list[np.ndarray]) -> np.ndarray:
        """(height, width) bool: texels whose centre lies in the polygon of 3D ``rings``."""
        return self.rasterize([self.to_texels(r) for r in rings]).astype(bool)


def rasterize(mask: np.ndarray, rings: list[np.ndarray], value: int = 1) -> np.ndarray:
    """Fill the even-odd region of (k, 2) texel-coordinate ``rings`` (holes fall out; texel (i, j)
    is filled when its centre (i + 0.5, j + 0.5) is inside) into uint8 ``mask``, in place."""
    scaled = [np.round((np.asarray(r, np.float64) - 0.5) * (1 << SHIFT)).astype(np.int32)
              for r in rings if len(r) >= 3]
    if scaled:
        cv2.fillPoly(mask, scaled, int(value), lineType=cv2.LINE_8, shift=SHIFT)
    return mask


def check_texels_per_metre(value, source: str = "texels_per_metre") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise SnapwrightError(f"must be a number, got {value!r}", source)
    if not 1 <= value <= 5000:
        raise SnapwrightError(f"must be between 1 and 5000 texels per metre, got {value}", source)
    return float(value)
