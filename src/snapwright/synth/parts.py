"""Convex building parts as intersections of labelled half-spaces.

A building is a union of convex parts (a house body with its roof, a dormer, a
chimney, a balcony slab...).  Each part is given by half-spaces ``n . x <= d``,
each carrying the semantic label of the face it bounds, so the part's faces
and their labels follow from the half-spaces alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import HalfspaceIntersection

from snapwright.geometry import plane_frame

EPS = 1e-7  # metres: what counts as "on" a plane


@dataclass(frozen=True)
class Halfspace:
    """The points x with normal . x <= offset; ``normal`` is the outward unit normal."""

    normal: np.ndarray
    offset: float
    label: str

    @staticmethod
    def through(point, normal, label: str) -> "Halfspace":
        normal = np.asarray(normal, dtype=np.float64)
        normal = normal / np.linalg.norm(normal)
        return Halfspace(normal, float(normal @ np.asarray(point, dtype=np.float64)), label)


@dataclass(frozen=True)
class Face:
    ring: np.ndarray      # (k, 3) corners, counter-clockwise seen from outside
    normal: np.ndarray    # outward unit normal
    offset: float         # normal . x on the face
    label: str


class ConvexPart:
    """A bounded convex polyhedron; ``faces`` are its non-degenerate boundary polygons."""

    def __init__(self, halfspaces: list[Halfspace], name: str):
        self.halfspaces = halfspaces
        self.name = name
        self.faces = self._faces()

    def _faces(self) -> list[Face]:
        a = np.array([h.normal for h in self.halfspaces])
        b = np.array([h.offset for h in self.halfspaces])
        # Chebyshev centre: the interior point deepest inside every half-space
        norms = np.linalg.norm(a, axis=1)
        lp = linprog(np.r_[np.zeros(3), -1.0], A_ub=np.c_[a, norms], b_ub=b, bounds=[(None, None)] * 3 + [(0, None)])
        if not lp.success or lp.x[3] <= EPS:
            raise ValueError(f"building part {self.name!r} is empty or flat")
        corners = HalfspaceIntersection(np.c_[a, -b], lp.x[:3]).intersections
        corners = _unique_rows(corners)
        faces = []
        for h in self.halfspaces:
            on = corners[np.abs(corners @ h.normal - h.offset) < 1e3 * EPS]
            if len(on) < 3:
                continue  # redundant half-space: no face
            u, v = plane_frame(h.normal)
            centre = on.mean(axis=0)
            angle = np.arctan2((on - centre) @ v, (on - centre) @ u)
            faces.append(Face(on[np.argsort(angle)], h.normal, h.offset, h.label))
        return faces


def _unique_rows(points: np.ndarray, decimals: int = 6) -> np.ndarray:
    _, index = np.unique(np.round(points, decimals), axis=0, return_index=True)
    return points[np.sort(index)]


def box(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float, name: str,
        side: str = "wall", top: str = "roof", bottom: str = "ground") -> ConvexPart:
    """An axis-aligned box with the given face labels."""
    return ConvexPart([
        Halfspace.through((x0, 0, 0), (-1, 0, 0), side), Halfspace.through((x1, 0, 0), (1, 0, 0), side),
        Halfspace.through((0, y0, 0), (0, -1, 0), side), Halfspace.through((0, y1, 0), (0, 1, 0), side),
        Halfspace.through((0, 0, z0), (0, 0, -1), bottom), Halfspace.through((0, 0, z1), (0, 0, 1), top),
    ], name)


def gabled(x0: float, x1: float, y0: float, y1: float, z0: float, eave: float, ridge: float, name: str,
           ridge_along: str = "x", hip_rise: float | None = None) -> ConvexPart:
    """A house body from z0 with a gable roof; eave and ridge are absolute heights.

    ``ridge_along`` is the axis of the ridge.  With ``hip_rise`` (the hip slope,
    rise per metre) the two gable ends become hipped roof faces.
    """
    walls = [Halfspace.through((x0, 0, 0), (-1, 0, 0), "wall"), Halfspace.through((x1, 0, 0), (1, 0, 0), "wall"),
             Halfspace.through((0, y0, 0), (0, -1, 0), "wall"), Halfspace.through((0, y1, 0), (0, 1, 0), "wall"),
             Halfspace.through((0, 0, z0), (0, 0, -1), "ground")]
    across, along = (1, 0) if ridge_along == "x" else (0, 1)
    lo, hi = np.array([x0, y0]), np.array([x1, y1])
    slope = (ridge - eave) / ((hi[across] - lo[across]) / 2)
    roofs = _roof_pair(across, lo[across], hi[across], eave, slope)
    if hip_rise is not None:
        roofs += _roof_pair(along, lo[along], hi[along], eave, hip_rise)
    return ConvexPart(walls + roofs, name)


def _roof_pair(axis: int, lo: float, hi: float, eave: float, rise: float) -> list[Halfspace]:
    """Two roof planes rising by ``rise`` per metre from the eave lines at ``lo`` and ``hi`` on ``axis``."""
    unit = np.eye(3)

    def eave_point(coordinate: float) -> np.ndarray:
        point = np.array([0.0, 0.0, eave])
        point[axis] = coordinate
        return point

    return [Halfspace.through(eave_point(lo), unit[2] - rise * unit[axis], "roof"),
            Halfspace.through(eave_point(hi), unit[2] + rise * unit[axis], "roof")]


def prism(footprint: np.ndarray, z0: float, roof_point, roof_normal, name: str) -> ConvexPart:
    """A vertical prism over a convex counter-clockwise footprint (k, 2) under one roof plane."""
    halfspaces = [Halfspace.through((0, 0, z0), (0, 0, -1), "ground"),
                  Halfspace.through(roof_point, roof_normal, "roof")]
    for a, b in zip(footprint, np.roll(footprint, -1, axis=0)):
        edge = b - a
        halfspaces.append(Halfspace.through((a[0], a[1], 0), (edge[1], -edge[0], 0), "wall"))
    return ConvexPart(halfspaces, name)
