"""Model quality: Metro-style surface distances and watertightness."""

from snapwright.evaluate.metro import (DistanceStats, evaluate_against_points, evaluate_against_reference,
                                       mean_by_reference_face, point_to_mesh_distances, sample_surface)
from snapwright.evaluate.watertight import Watertightness, watertightness

__all__ = ["DistanceStats", "evaluate_against_reference", "evaluate_against_points", "mean_by_reference_face",
           "point_to_mesh_distances", "sample_surface", "Watertightness", "watertightness"]
