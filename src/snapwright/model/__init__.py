"""The model: planes with 2D frames and planar polygons drawn in them."""

from snapwright.model.plane import Plane
from snapwright.model.polygon import PlanarPolygon, soup_to_mesh

__all__ = ["Plane", "PlanarPolygon", "soup_to_mesh"]
