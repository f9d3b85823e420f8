"""How well the photos fix a polygon placed from them: the covariance of its corners by first-order
propagation of the sketch's pixel noise through the very computation that placed them.

A corner triangulated from several shots (thesis 6.4.1) is fixed in 3D, weakly along the rays when
the baseline is short; a corner lifted onto a plane (6.4.2-6.4.3, or a DLT corner re-lifted onto an
adopted segment plane) only within the plane: its offset is the plane's, which the snap's E_ref
judges. The derivatives are taken numerically, so they hold for the DLT as it is (its algebraic
error weights far shots more than the reprojection error would) and for whatever plane fit or
re-lifting follows it. The snap uses the result to bound how far it may move the polygon
(:mod:`snapwright.snap.bounds`).
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from snapwright.errors import SnapwrightError

#: px: the standard deviation of a sketched corner snapped to the photo's edges (6.5.2; the
#: sketch benchmark has 710 of 730 snapped sketches within 2 px of the truth)
PIXEL_SIGMA = 1.0
STEP = 1e-3   # px: the finite-difference step (the placements are smooth in the pixels)

Placement = Callable[[list[np.ndarray]], np.ndarray]   # per view (K, 2) pixels -> (K, 3) corners


def corner_covariances(place: Placement, pixels: Sequence[np.ndarray], sigma: float = PIXEL_SIGMA) -> np.ndarray:
    """(K, 3, 3) covariances of the corners ``place(pixels)`` makes, each pixel coordinate of every
    view with standard deviation ``sigma`` and independent of the others."""
    if not sigma > 0:
        raise SnapwrightError(f"must be positive, got {sigma}", "sigma")
    views = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in pixels]
    base = np.asarray(place(views), dtype=np.float64)
    columns = []
    for v, view in enumerate(views):
        for index in np.ndindex(view.shape):
            moved = [p.copy() for p in views]
            moved[v][index] += STEP
            columns.append((np.asarray(place(moved)) - base) / STEP)
    jacobian = np.stack(columns, axis=-1)                             # (K, 3, observations)
    return sigma ** 2 * np.einsum("kio,kjo->kij", jacobian, jacobian)


def sketch_sigma(residuals: np.ndarray, dof_per_corner: int) -> float:
    """The pixel noise of a sketch: at least PIXEL_SIGMA, more where the reprojection residuals
    (V, K) say so (their RMS with the corners' ``dof_per_corner`` unknowns taken off)."""
    residuals = np.asarray(residuals, dtype=np.float64)
    views, corners = residuals.shape
    spare = 2 * views * corners - dof_per_corner * corners
    if spare <= 0:
        return PIXEL_SIGMA
    return max(PIXEL_SIGMA, float(np.sqrt(np.sum(residuals ** 2) / spare)))


def placement_information(place: Placement, pixels: Sequence[np.ndarray], sigma: float = PIXEL_SIGMA) -> np.ndarray:
    """(3, 3) the information (inverse covariance, 1 / length^2) of the polygon ``place(pixels)``
    makes, as a whole: the pseudo-inverse of its corners' mean covariance (none along a plane's
    normal when the corners are lifted onto it)."""
    covariance = corner_covariances(place, pixels, sigma).mean(axis=0)
    return np.linalg.pinv(covariance, rcond=1e-9, hermitian=True)
