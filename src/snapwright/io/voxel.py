"""Voxel thinning that works chunk by chunk, so a cloud larger than memory can be reduced.

One point per occupied voxel survives: the first one seen, which makes the
result independent of the chunk size and deterministic for a given file.
"""

from __future__ import annotations

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.io.pointcloud import PointCloud

_BITS = 21  # voxel indices per axis are packed into one int64 key


class VoxelThinner:
    """Feed chunks with :meth:`add`; :meth:`result` is the thinned cloud.

    origin: (3,) lower corner of the grid (any point at or below the data works).
    size:   voxel edge length, in the cloud's units, > 0.
    """

    def __init__(self, origin: np.ndarray, size: float):
        if not np.isfinite(size) or size <= 0:
            raise SnapwrightError(f"voxel size must be a positive number, got {size}", "voxel")
        self.origin = np.asarray(origin, dtype=np.float64)
        self.size = float(size)
        self._keys = np.zeros(0, dtype=np.int64)  # sorted keys of voxels already taken
        self._parts: list[PointCloud] = []

    def _key(self, points: np.ndarray) -> np.ndarray:
        index = np.floor((points - self.origin) / self.size).astype(np.int64)
        if index.size and (index.min() < 0 or index.max() >= 1 << _BITS):
            raise SnapwrightError(
                f"voxel size {self.size:g} is too small for the extent of the cloud "
                f"(more than {1 << _BITS} voxels along an axis)", "voxel")
        return (index[:, 0] << (2 * _BITS)) | (index[:, 1] << _BITS) | index[:, 2]

    def add(self, chunk: PointCloud) -> None:
        keys = self._key(chunk.points)
        unique, first = np.unique(keys, return_index=True)
        if len(self._keys):
            position = np.searchsorted(self._keys, unique).clip(max=len(self._keys) - 1)
            fresh = self._keys[position] != unique
            unique, first = unique[fresh], first[fresh]
        # both runs are sorted, so a stable (tim)sort merges them in linear time
        self._keys = np.sort(np.concatenate([self._keys, unique]), kind="stable")
        self._parts.append(chunk.subset(np.sort(first)))

    def result(self) -> PointCloud:
        return PointCloud.concatenate(self._parts)


def voxel_thin(cloud: PointCloud, size: float) -> PointCloud:
    """One point per voxel of edge ``size`` (the first in the cloud's order)."""
    thinner = VoxelThinner(cloud.bounds[0], size)
    thinner.add(cloud)
    return thinner.result()
