"""The mean distance a synthetic scan's noise allows: what the best per-face fits would reach.

:func:`snapwright.evaluate.faces.offset_floor` bounds a model's max distance; :func:`mean_floor`
is its counterpart for the mean. Every truth region gets the offset error of the efficient fit
to its own points (least squares with the true normal); the ground, which no scanner sees, gets
the error of the maximum-likelihood height of where its walls' points end
(:func:`snapwright.snap.close.ground_height`, given the scan's true noise). Weighted by area,
these |offset errors| are the model-to-truth mean of a model whose faces sit at those fits. It
is a floor for face-by-face fitting: normal errors are left out (snapping holds walls upright and
square), and a model whose faces share planes or lean on their snapped neighbours can come in
somewhat below it (0.9 to 1.7 times it on the simple types, median 1.09).

The ground fit comes with its Cramer-Rao bound. Wall points spread evenly in height above the
ground g, at r points per unit of height, then blurred by Gaussian noise of scale s, have
density proportional to Phi((z - g) / s); the Fisher information about g is r C / s with
C = int phi(x)^2 / Phi(x) dx ~ 0.903, so no unbiased estimate has a standard deviation below
sqrt(s / (C r)): the error shrinks with the root of the points per height, not of all points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.stats import norm

from snapwright.errors import SnapwrightError
from snapwright.evaluate.faces import Region, fitted_offsets, point_regions
from snapwright.io.mesh import PolygonMesh
from snapwright.io.pointcloud import PointCloud
from snapwright.snap.close import ground_height
from snapwright.snap.extrude import edge_faces

# C of the module docstring: the information about a blurred edge per point per unit of height,
# times the noise scale
EDGE_INFORMATION = quad(lambda x: np.exp(2 * norm.logpdf(x) - norm.logcdf(x)), -40, 40)[0]


@dataclass(frozen=True)
class GroundFit:
    """One unscanned ground region and the best height its walls' points give (scan units)."""

    region: int        # index in evaluate.faces.truth_regions
    height: float      # the truth's
    estimate: float    # maximum likelihood from the bounding walls' points, with the true noise
    bound: float       # Cramer-Rao standard deviation of any unbiased estimate from those points


@dataclass(frozen=True)
class MeanFloor:
    mean: float              # area-weighted |offset error| of the best fits / diagonal
    ground: float            # the ground regions' part of ``mean``
    grounds: list[GroundFit]
    shares: np.ndarray       # (R,) each truth region's share of the area
    offsets: np.ndarray      # (R,) |offset error| of its best fit / diagonal; NaN for too few points


def scan_noise(truth: PolygonMesh, scan: PointCloud) -> float:
    """The noise scale per coordinate: the RMS distance of the points to their own truth planes."""
    regions, _, point_region = point_regions(truth, scan)
    return _noise(regions, point_region, scan.points)


def _noise(regions: list[Region], point_region: np.ndarray, points: np.ndarray) -> float:
    own = np.flatnonzero(point_region >= 0)
    if not len(own):
        raise SnapwrightError("has no point on a truth face", "scan")
    normals = np.array([r.plane.normal for r in regions])[point_region[own]]
    offsets = np.array([r.plane.offset for r in regions])[point_region[own]]
    return float(np.sqrt(np.mean((np.einsum("ij,ij->i", points[own], normals) - offsets) ** 2)))


def ground_fits(truth: PolygonMesh, scan: PointCloud, noise: float | None = None) -> list[GroundFit]:
    """The ground regions (label ``ground``), each with the best height its walls' points give:
    the walls are the regions sharing an edge with it. ``noise`` defaults to :func:`scan_noise`."""
    regions, region_of, point_region = point_regions(truth, scan)
    noise = _noise(regions, point_region, scan.points) if noise is None else noise
    owner = edge_faces(truth.faces)
    fits = []
    for index, region in enumerate(regions):
        if truth.groups[region.faces[0]] != "ground":
            continue
        rims: dict[int, float] = {}   # per bounding wall: the length of its edge on the ground
        for face in (truth.faces[f] for f in region.faces):
            for a, b in zip(face.tolist(), np.roll(face, -1).tolist()):
                other = owner.get((b, a))
                if other is not None and region_of[other] != index:
                    wall = int(region_of[other])
                    rims[wall] = rims.get(wall, 0.0) + float(np.linalg.norm(truth.vertices[a] - truth.vertices[b]))
        # points per unit of height along the ground: each wall's density over its rim
        rate = sum(length * np.sum(point_region == wall) / max(regions[wall].shape.area, 1e-300)
                   for wall, length in rims.items())
        bound = float(np.sqrt(noise / (EDGE_INFORMATION * rate))) if rate > 0 else np.inf
        height = float(np.mean(truth.vertices[np.concatenate([truth.faces[f] for f in region.faces]), 2]))
        z = scan.points[np.isin(point_region, list(rims)), 2]
        fits.append(GroundFit(index, height, ground_height(z, height, noise), bound))
    return fits


def mean_floor(truth: PolygonMesh, scan: PointCloud, min_points: int = 50) -> MeanFloor:
    """The model-to-truth mean, relative to the diagonal, of faces at their best fits (module
    docstring); regions with fewer than ``min_points`` points and no ground fit count as exact."""
    regions, _, point_region = point_regions(truth, scan)
    shares = np.array([r.shape.area for r in regions])
    shares /= shares.sum()
    offsets = np.abs(fitted_offsets(regions, point_region, scan.points, min_points)) / truth.diagonal
    grounds = ground_fits(truth, scan)
    ground_regions = [g.region for g in grounds]
    offsets[ground_regions] = [abs(g.estimate - g.height) / truth.diagonal for g in grounds]
    ground = float(np.sum(shares[ground_regions] * offsets[ground_regions]))
    return MeanFloor(float(np.nansum(shares * offsets)), ground, grounds, shares, offsets)
