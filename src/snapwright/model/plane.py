"""A supporting plane n . x = d with the 2D frame its polygons are drawn in."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from snapwright.geometry import plane_frame


@dataclass(frozen=True)
class Plane:
    """Unit ``normal`` (3,) and ``offset`` d; the frame is origin = d n with axes (u, v), u x v = n."""

    normal: np.ndarray
    offset: float
    u: np.ndarray = field(init=False, repr=False)
    v: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        normal = np.asarray(self.normal, dtype=np.float64)
        normal = normal / np.linalg.norm(normal)
        object.__setattr__(self, "normal", normal)
        u, v = plane_frame(normal)
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "v", v)

    @property
    def origin(self) -> np.ndarray:
        return self.normal * self.offset

    def to_2d(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) frame coordinates of (N, 3) points (projected onto the plane)."""
        local = np.asarray(points, dtype=np.float64) - self.origin
        return np.column_stack([local @ self.u, local @ self.v])

    def to_3d(self, flat: np.ndarray) -> np.ndarray:
        """(N, 3) points of (N, 2) frame coordinates."""
        flat = np.asarray(flat, dtype=np.float64).reshape(-1, 2)
        return self.origin + flat[:, :1] * self.u + flat[:, 1:2] * self.v

    def distance(self, points: np.ndarray) -> np.ndarray:
        """(N,) signed distances of (N, 3) points."""
        return np.asarray(points, dtype=np.float64) @ self.normal - self.offset
