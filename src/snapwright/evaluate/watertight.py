"""Is the model closed? Boundary and non-manifold edges after welding coincident vertices."""

from __future__ import annotations

from dataclasses import dataclass

from snapwright.geometry import conform, edge_use_counts, weld
from snapwright.io.mesh import PolygonMesh

WELD_TOLERANCE = 1e-6  # relative to the bounding-box diagonal


@dataclass(frozen=True)
class Watertightness:
    boundary_edges: int      # edges used by one face side only: holes or cracks
    nonmanifold_edges: int   # edges used by more than two face sides
    t_junctions: int         # vertices lying inside another face's edge (resolved before counting)

    @property
    def closed(self) -> bool:
        return self.boundary_edges == 0 and self.nonmanifold_edges == 0


def watertightness(mesh: PolygonMesh, relative_tolerance: float = WELD_TOLERANCE) -> Watertightness:
    """Weld vertices closer than ``relative_tolerance`` x diagonal, split edges at T-junctions, count.

    A T-junction (a vertex of one face lying on an edge of its neighbour) is
    geometrically closed, so the edge is split there before counting; how many
    there were is reported separately for tools that need conforming meshes.
    """
    tolerance = relative_tolerance * mesh.diagonal
    welded, inserted = conform(weld(mesh, tolerance), tolerance)
    counts = edge_use_counts(welded).values()
    return Watertightness(boundary_edges=sum(1 for c in counts if c == 1),
                          nonmanifold_edges=sum(1 for c in counts if c > 2),
                          t_junctions=inserted)
