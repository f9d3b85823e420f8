"""How wide the scan's gaps are where polygons must meet, and whether a model's open edges lie there.

Issue 4 asks for a closed model "where the gap is below r_max": snapping (thesis 5.5.1) only
matches elements within r_max of each other and of their planes' intersection line, so a crease
whose points an occlusion removed further than r_max from it may stay open. The gap at a point of
a truth crease (an edge between two truth regions, see :func:`snapwright.evaluate.faces.truth_regions`)
is the distance from it to the nearest scan point of the further of its two faces: how far that
face's outline stands off the crease. The unscanned ground counts as no side (the closing builds
it). Without holes this is about the sampling spacing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from snapwright.evaluate.faces import point_regions
from snapwright.geometry import edge_use_counts
from snapwright.io.mesh import PolygonMesh
from snapwright.io.pointcloud import PointCloud


@dataclass(frozen=True)
class CreaseGaps:
    samples: np.ndarray    # (M, 3) points along the truth's creases
    gaps: np.ndarray       # (M,) the gap at each

    def largest(self) -> float:
        return float(self.gaps.max()) if len(self.gaps) else 0.0

    def open_edges_explained(self, model: PolygonMesh, r_max: float) -> bool:
        """Does every open edge of ``model`` (boundary or non-manifold, by vertex index) lie near
        a crease gap wider than ``r_max`` (within twice that gap of some sample where it was
        measured: the outline of an occlusion reaches about its width away from the crease, and
        the nearest sample may be the hole's rim, where the gap is smallest)?"""
        wide = self.gaps > r_max
        edges = np.array([e for e, count in edge_use_counts(model).items() if count != 2], dtype=np.int64)
        if not len(edges):
            return True
        if not wide.any():
            return False
        samples, reach = self.samples[wide], 2 * self.gaps[wide]
        middles = model.vertices[edges].mean(axis=1)
        candidates = cKDTree(samples).query_ball_point(middles, float(reach.max()))
        return all(len(near) and np.any(np.linalg.norm(samples[near] - middle, axis=1) <= reach[near])
                   for middle, near in zip(middles, candidates))


def crease_gaps(truth: PolygonMesh, scan: PointCloud, step: float) -> CreaseGaps:
    """The gaps along every crease of ``truth``, sampled every ``step``, against ``scan``'s points
    (its ``face`` attribute names each point's truth face; outliers, -1, are no face's)."""
    _, region_of, point_region = point_regions(truth, scan)
    ground = {int(region_of[f]) for f, group in enumerate(truth.groups) if group == "ground"}
    faces_at: dict[tuple[int, int], list[int]] = {}
    for index, face in enumerate(truth.faces):
        for a, b in zip(face.tolist(), np.roll(face, -1).tolist()):
            faces_at.setdefault((min(a, b), max(a, b)), []).append(index)
    trees = {int(r): cKDTree(scan.points[point_region == r]) for r in np.unique(point_region[point_region >= 0])}
    samples, gaps = [], []
    for (a, b), faces in faces_at.items():
        sides = {int(region_of[f]) for f in faces}
        if len(sides) < 2:
            continue     # inside a region: no crease
        ends = truth.vertices[[a, b]]
        count = max(2, int(np.ceil(np.linalg.norm(ends[1] - ends[0]) / step)) + 1)
        along = ends[0] + np.linspace(0.0, 1.0, count)[:, None] * (ends[1] - ends[0])
        # a scanned side with no point at all is as far off as the crease is long
        far = np.full(count, float(np.linalg.norm(ends[1] - ends[0])))
        apart = [trees[r].query(along)[0] if r in trees else far for r in sides - ground]
        if apart:
            samples.append(along)
            gaps.append(np.max(apart, axis=0))
    if not samples:
        return CreaseGaps(np.zeros((0, 3)), np.zeros(0))
    return CreaseGaps(np.concatenate(samples), np.concatenate(gaps))
