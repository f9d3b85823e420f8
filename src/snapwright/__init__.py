"""Snapwright: clean, closed, low-polygon building models from scans and photos."""

from snapwright.errors import SnapwrightError
from snapwright.io import PointCloud, PolygonMesh, read_cloud, read_mesh, write_cloud, write_mesh

__version__ = "0.1.0"
__all__ = ["SnapwrightError", "PointCloud", "PolygonMesh", "read_cloud", "read_mesh", "write_cloud", "write_mesh"]
