"""How well a polygon's points fix its plane at a place: the least-squares plane's standard error.

A plane fitted by least squares to n points of noise sigma has, at an in-plane offset d from the
points' mean, a height uncertain by sigma sqrt(1/n + d^T S^-1 d), S the in-plane scatter matrix of
the points about their mean (the variance of a linear regression's prediction). Near the middle of
a large face that is a fraction of a millimetre; at the corner of a small face many centimetres.
"""

from __future__ import annotations

import numpy as np

from snapwright.geometry import plane_frame


def height_standard_error(points: np.ndarray, normal: np.ndarray, noise: float, at: np.ndarray) -> np.ndarray:
    """(K,) the standard error of the height, along ``normal``, of a least-squares plane through
    ``points`` (N, 3) of noise ``noise`` at the places ``at`` (K, 3); inf where under three points
    fix no plane."""
    if len(points) < 3:
        return np.full(len(at), np.inf)
    frame = np.column_stack(plane_frame(normal))
    centre = points.mean(axis=0)
    flat = (points - centre) @ frame
    scatter = flat.T @ flat
    if np.linalg.cond(scatter) > 1e12:      # collinear points: the plane turns freely about them
        return np.full(len(at), np.inf)
    offset = (at - centre) @ frame
    leverage = np.einsum("ki,ij,kj->k", offset, np.linalg.inv(scatter), offset)
    return noise * np.sqrt(1.0 / len(points) + leverage)
