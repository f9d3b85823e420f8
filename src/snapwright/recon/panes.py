"""Recessed panes inside a wall's band made segments of their own (issue 3: every face of the data
gets its polygon in phase 1).

A door or a window pane set back by about the noise lies within its wall's RANSAC band: the wall's
segment claims its points, and LMedS with the cell test of ``recon.planes`` keeps the wall's plane
clear of them (thesis 5.4.1, Figure 5.2), but no polygon comes for the pane. The thesis splits such
a parallel structure by hand (5.6.6: k-means, k = 2, on the distances to the plane). Point by point
a 0.1 m recess at a noise of 0.08 m cannot be told apart, so the pane is found where its cells stand
out, as the openings stage finds it in a closed model's walls (``recesses.find_recesses``: the
residual map, grown regions under region_null's false-alarm bound, rectangles whose edges are
blurred steps placed by least squares), run here on the wall segment's points.

Its plane is parallel to the wall (the cells found it as a shift of the wall's plane; a plane of its
own few hundred points would be tilted by about a degree) at the offset of a least-squares fit of
the blurred step: the isotropic noise carries wall points over the rectangle's edges as much as off
the wall, so the mean of the points over the rectangle would lie a tenth of the depth too near the
wall. Its points are the wall segment's over the rectangle (less a rim of half a noise deviation,
left to the wall) and the unclaimed ones there facing the wall's way within the openings' band: the
pane's far tail, which the wall's band cut off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from snapwright.export.semantics import ROOF_SINE
from snapwright.model import Plane
from snapwright.recon.planes import CELL_POINTS
from snapwright.recon.recesses import FACING, NOISE_FLOOR, find_recesses

CLEAR = 0.5         # noise deviations inside the rectangle's edges where a pane's points begin
STEP_REACH = 4.0    # noise deviations round the rectangle whose points place the step (its blur is
                    # under 1e-4 beyond)


@dataclass(frozen=True)
class Pane:
    """A recessed pane: its plane and the points it claims."""

    plane: Plane
    members: np.ndarray     # point indices, in index order; no two panes share one


def recessed_panes(planes: list[Plane], members: list[np.ndarray], labels: np.ndarray, points: np.ndarray,
                   normals: np.ndarray, noise: float, band: float, min_points: int, spacing: float) -> list[Pane]:
    """The panes recessed into the wall segments (``planes[k]`` with point indices ``members[k]``;
    ``labels`` the segment of each point, -1 unclaimed) that hold at least ``min_points`` points.

    ``noise`` is the points' standard deviation, ``band`` how far behind its wall a pane's points
    may lie (the openings stage's band: the RANSAC band and the noise's tail beyond it), ``spacing``
    the points' mean spacing (a noise-free scan still places them no finer: the least noise assumed
    is recesses' NOISE_FLOOR of it, as in the openings stage).
    """
    noise = max(noise, NOISE_FLOOR * spacing)
    unclaimed = np.flatnonzero(labels < 0)
    taken = np.zeros(len(points), dtype=bool)   # by a pane already (two walls' unclaimed tails may meet)
    panes = []
    for plane, index in zip(planes, members):
        if abs(plane.normal[2]) > ROOF_SINE or len(index) < 4 * CELL_POINTS:
            continue   # roof windows sit flush with or above their roof
        candidates = np.union1d(index, _tail(plane, index, unclaimed, points, normals, band))
        flat = plane.to_2d(points[candidates])
        residual = points[candidates] @ plane.normal - plane.offset
        for recess in find_recesses(plane, points[candidates], noise):
            if recess.depth <= 0:
                continue   # standing out of the wall: not an opening
            # the points near an edge are nearly as likely the wall's (the blur), and a wall keeps the
            # strip under a door's sill, which a pane reaching its edge would break into a notch
            inner = recess.box + CLEAR * noise * np.array([[1.0], [-1.0]])
            over = np.all((flat >= inner[0]) & (flat <= inner[1]), axis=1) & ~taken[candidates]
            if over.sum() < min_points:
                continue
            taken[candidates[over]] = True
            offset = plane.offset + step_level(flat, residual, recess.box, noise)
            panes.append(Pane(Plane(plane.normal, offset), candidates[over]))
    return panes


def _tail(plane: Plane, index: np.ndarray, unclaimed: np.ndarray, points: np.ndarray, normals: np.ndarray,
          band: float) -> np.ndarray:
    """The unclaimed points within ``band`` of the wall, facing its way, over its segment's extent:
    a pane's far tail, which the wall's own band left out."""
    near = unclaimed[np.abs(points[unclaimed] @ plane.normal - plane.offset) <= band]
    near = near[normals[near] @ plane.normal >= FACING]
    flat, extent = plane.to_2d(points[near]), plane.to_2d(points[index])
    return near[np.all((flat >= extent.min(axis=0)) & (flat <= extent.max(axis=0)), axis=1)]


def step_level(flat: np.ndarray, residual: np.ndarray, box: np.ndarray, sigma: float) -> float:
    """The pane's offset from the wall's plane (negative: behind it) by least squares on the
    points round the rectangle ``box`` [[u0, v0], [u1, v1]]: each point's expected residual is the
    wall's level plus the pane's step times the chance that isotropic noise of ``sigma`` carried
    it from over the rectangle (the Gaussian's mass over the box, exact for a rectangle)."""
    reach = STEP_REACH * sigma
    near = np.all((flat > box[0] - reach) & (flat < box[1] + reach), axis=1)
    within = np.prod(ndtr((box[1] - flat[near]) / sigma) - ndtr((box[0] - flat[near]) / sigma), axis=1)
    design = np.column_stack([np.ones(len(within)), within])
    wall, step = np.linalg.lstsq(design, residual[near], rcond=None)[0]
    return float(wall + step)
