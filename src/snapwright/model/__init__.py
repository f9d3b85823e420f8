"""The model: planes with 2D frames and planar polygons drawn in them."""

from snapwright.model.plane import Plane
from snapwright.model.polygon import PlanarPolygon, polygons_from_mesh, soup_to_mesh

__all__ = ["Plane", "PlanarPolygon", "polygons_from_mesh", "soup_to_mesh"]
