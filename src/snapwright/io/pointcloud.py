"""The point-cloud type shared by every reader, writer and algorithm."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from snapwright.errors import SnapwrightError


@dataclass
class PointCloud:
    """Points with optional normals, colours and named per-point attributes.

    points:     (N, 3) float64, metres (or whatever unit the source used).
    normals:    (N, 3) float64 unit vectors, or None.
    colors:     (N, 3) uint8 RGB, or None.
    attributes: name -> (N,) array of any numeric dtype (intensity,
                classification, labels, ...), kept through reading and writing.
    """

    points: np.ndarray
    normals: np.ndarray | None = None
    colors: np.ndarray | None = None
    attributes: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.points = np.ascontiguousarray(self.points, dtype=np.float64).reshape(-1, 3)
        n = len(self.points)
        if self.normals is not None:
            self.normals = np.ascontiguousarray(self.normals, dtype=np.float64).reshape(-1, 3)
            _check_length("normals", self.normals, n)
        if self.colors is not None:
            self.colors = np.ascontiguousarray(self.colors).reshape(-1, 3).astype(np.uint8, copy=False)
            _check_length("colors", self.colors, n)
        for name, values in list(self.attributes.items()):
            values = np.asarray(values)
            if values.ndim != 1:
                raise SnapwrightError(f"attribute {name!r} must be one value per point, got shape {values.shape}")
            _check_length(f"attribute {name!r}", values, n)
            self.attributes[name] = values

    def __len__(self) -> int:
        return len(self.points)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) array: minimum and maximum corner of the bounding box."""
        return bounding_box(self.points, "cloud")

    @property
    def diagonal(self) -> float:
        """Length of the bounding-box diagonal, the scale every relative parameter uses."""
        lo, hi = self.bounds
        return float(np.linalg.norm(hi - lo))

    def subset(self, index: np.ndarray) -> "PointCloud":
        """The points selected by a boolean mask or an index array, with all their data."""
        return PointCloud(
            self.points[index],
            None if self.normals is None else self.normals[index],
            None if self.colors is None else self.colors[index],
            {k: v[index] for k, v in self.attributes.items()},
        )

    @staticmethod
    def concatenate(clouds: list["PointCloud"]) -> "PointCloud":
        """One cloud of all points; normals, colours and attributes kept where every part has them."""
        if not clouds:
            return PointCloud(np.zeros((0, 3)))
        normals = colors = None
        if all(c.normals is not None for c in clouds):
            normals = np.concatenate([c.normals for c in clouds])
        if all(c.colors is not None for c in clouds):
            colors = np.concatenate([c.colors for c in clouds])
        shared = set(clouds[0].attributes).intersection(*(c.attributes for c in clouds[1:]))
        attributes = {k: np.concatenate([c.attributes[k] for c in clouds]) for k in sorted(shared)}
        return PointCloud(np.concatenate([c.points for c in clouds]), normals, colors, attributes)


def bounding_box(points: np.ndarray, what: str) -> np.ndarray:
    """(2, 3) minimum and maximum corner of (N, 3) ``points``; refused when there are none."""
    if len(points) == 0:
        raise SnapwrightError(f"the {what} has no points, so it has no bounding box")
    return np.stack([points.min(axis=0), points.max(axis=0)])


def _check_length(what: str, values: np.ndarray, n: int) -> None:
    if len(values) != n:
        raise SnapwrightError(f"{what} has {len(values)} entries for {n} points")


def validate_cloud(cloud: PointCloud, source: str) -> PointCloud:
    """Reject clouds no algorithm can use: no points, or non-finite coordinates."""
    if len(cloud) == 0:
        raise SnapwrightError("the file holds zero points", source)
    bad = ~np.isfinite(cloud.points).all(axis=1)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise SnapwrightError(
            f"{int(bad.sum())} point(s) have NaN or infinite coordinates (first at index {first})", source
        )
    return cloud


def colors_to_uint8(values: np.ndarray) -> np.ndarray:
    """Colour channels of any common encoding as uint8: floats in [0, 1], 8 or 16 bits."""
    values = np.asarray(values)
    if values.dtype == np.uint8:
        return values
    if np.issubdtype(values.dtype, np.floating):
        finite = values[np.isfinite(values)]
        scale = 255.0 if finite.size == 0 or finite.max() <= 1.0 else 1.0
        return np.clip(np.rint(np.nan_to_num(values) * scale), 0, 255).astype(np.uint8)
    if values.size and values.max() > 255:
        return (values // 257).clip(0, 255).astype(np.uint8)
    return values.clip(0, 255).astype(np.uint8)
