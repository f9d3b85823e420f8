"""The hierarchy of openings a reconstruction cut into its walls (thesis section 5.6.5: a child
polygon, the hole it leaves in its parent, and the side faces between them).

The automatic reconstruction (:mod:`snapwright.recon.recesses`) writes a recessed window as a
hole in its wall, four reveals and a pane, welded into one closed mesh but with no links between
them. :func:`opening_hierarchy` finds those links again, so that a project holds the opening
exactly as the editor's ``connect`` makes one: the pane a child of the wall, the reveals side
faces of the pane. Exporters then write windows under their walls, and deleting a wall takes its
openings with it.
"""

from __future__ import annotations

import numpy as np
import shapely

from snapwright.model.polygon import PlanarPolygon

PANE_LABELS = ("window", "door")
PARALLEL = np.cos(np.radians(10.0))   # a pane stands within this angle of parallel to its wall
OVERLAP = 0.8                          # the wall's hole and the pane, seen along the wall, cover each other this much
ON_RIM = 1e-3                          # a reveal's corners lie on the rims within this share of the pane's size


def opening_hierarchy(polygons: list[PlanarPolygon]) -> tuple[list[int | None], list[int | None]]:
    """(parent, side_of) per polygon, as indices into ``polygons`` (None: no link).

    A pane (labelled window or door) is the child of the wall polygon one of whose holes it fills
    when seen along the wall's normal; a polygon whose corners all lie on that hole's rim or on the
    pane's outline is one of its reveals (parent and side_of the pane).
    """
    parent: list[int | None] = [None] * len(polygons)
    side_of: list[int | None] = [None] * len(polygons)
    corners = [np.concatenate([p.exterior_3d()] + [p.plane.to_3d(h) for h in p.holes]) for p in polygons]
    for pane, polygon in enumerate(polygons):
        if polygon.label not in PANE_LABELS or polygon.holes:
            continue
        found = _host(polygons, pane)
        if found is None:
            continue
        wall, hole = found
        parent[pane] = wall
        rims = np.concatenate([polygon.exterior_3d(), polygons[wall].plane.to_3d(polygons[wall].holes[hole])])
        tolerance = ON_RIM * np.sqrt(polygon.area)
        for other, points in enumerate(corners):
            if other in (pane, wall) or parent[other] is not None or polygons[other].label in PANE_LABELS:
                continue
            gaps = np.linalg.norm(points[:, None] - rims[None], axis=2).min(axis=1)
            if gaps.max() <= tolerance:
                parent[other] = side_of[other] = pane
    return parent, side_of


def _host(polygons: list[PlanarPolygon], pane: int) -> tuple[int, int] | None:
    """(wall, hole number) of the hole that pane ``pane`` fills, seen along the wall's normal, in a
    wall facing its way and nearer than its size."""
    polygon = polygons[pane]
    outline = polygon.exterior_3d()
    reach = np.sqrt(polygon.area)   # a recess is shallower than its pane is wide: not the facade opposite
    for wall, candidate in enumerate(polygons):
        if wall == pane or not candidate.holes or candidate.plane.normal @ polygon.plane.normal < PARALLEL \
                or np.abs(candidate.plane.distance(outline)).max() > reach:
            continue
        seen = shapely.Polygon(candidate.plane.to_2d(outline))
        for number, hole in enumerate(candidate.holes):
            opening = shapely.Polygon(hole)
            if not (seen.is_valid and opening.is_valid):
                continue
            shared = seen.intersection(opening).area
            if shared >= OVERLAP * max(seen.area, opening.area):
                return wall, number
    return None
