"""Reconstruction phase 1 (point cloud -> planar segments -> coarse polygons); in progress."""

from snapwright.recon.normals import estimate_normals

__all__ = ["estimate_normals"]
