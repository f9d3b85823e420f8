"""Reconstruction phase 1: point cloud -> planar segments -> coarse polygon soup."""

from snapwright.recon.normals import estimate_normals
from snapwright.recon.pipeline import Reconstruction, ReconstructParams, reconstruct

__all__ = ["estimate_normals", "reconstruct", "Reconstruction", "ReconstructParams"]
