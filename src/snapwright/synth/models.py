"""Synthetic models (not scans) for the editing tools: a building with windows not yet connected.

The windows are rectangles on planes parallel to a facade, recessed behind it, the way a
segmentation finds window panes: separate polygons that the hierarchy operation turns into
openings with reveals.
"""

from __future__ import annotations

import numpy as np

from snapwright.model import PlanarPolygon, Plane, polygons_from_mesh
from snapwright.synth.buildings import make_building


def building_with_windows(kind: str = "gable", seed: int = 0, *, rows: int = 1, columns: int = 2,
                          depth: float = 0.25, facades: int = 1,
                          door: bool = False) -> tuple[list[PlanarPolygon], list[list[int]]]:
    """The bare building's faces and, on each of the widest ``facades`` walls, a grid of window
    rectangles ``depth`` behind it (with ``door``, the first facade's lower right window is an
    unlabelled door rectangle from 0.1 m above the ground instead). Returns the polygons and, per
    facade, [wall index, window indices...]."""
    polygons = polygons_from_mesh(make_building(kind, seed, details=False))
    walls = [i for i, p in enumerate(polygons) if p.label == "wall" and abs(p.plane.normal[2]) < 1e-6]
    walls.sort(key=lambda i: -np.ptp(polygons[i].exterior_3d()[:, :2], axis=0).max())   # widest first
    groups = []
    for wall in sorted(walls[:facades]):
        face = polygons[wall]
        # the wall's frame axes are not aligned with up: place windows in (along, up) coordinates
        up = np.array([0.0, 0.0, 1.0])
        along = np.cross(up, face.plane.normal)
        corners = face.exterior_3d()
        origin = corners.min(axis=0)
        s_min, s_max = (corners - origin) @ along, (corners - origin) @ up
        # windows stay below the lowest corner above the base (a gable end's eaves)
        levels = np.unique(np.round(s_max, 6))
        width, height = s_min.max() - s_min.min(), min(levels[1] - levels[0], 3.0 * rows)
        recessed = Plane(face.plane.normal, face.plane.offset - depth)
        group = [wall]
        for row in range(rows):
            for column in range(columns):
                u0 = s_min.min() + width * (column + 0.25) / columns
                u1 = s_min.min() + width * (column + 0.75) / columns
                v0 = s_max.min() + height * (row + 0.3) / rows
                v1 = s_max.min() + height * (row + 0.7) / rows
                is_door = door and not groups and row == 0 and column == columns - 1
                if is_door:
                    v0, v1 = s_max.min() + 0.1, s_max.min() + 0.1 + min(2.1, 0.8 * height)
                ring = np.array([origin + along * u + up * v for u, v in ((u0, v0), (u1, v0), (u1, v1), (u0, v1))])
                ring -= depth * face.plane.normal
                polygons.append(PlanarPolygon(recessed, recessed.to_2d(ring), [], -1, "" if is_door else "window"))
                group.append(len(polygons) - 1)
        groups.append(group)
    return polygons, groups
