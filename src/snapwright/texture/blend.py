"""Gradient-domain (Poisson) blending of a texture made of several photos' pieces.

The texture is blended in the log domain: an exposure gain or a white-balance factor of a photo
is a constant there, and a cast shadow on a plane under a directional sun a constant ratio, so
guidance gradients taken inside one piece carry none of them. Regions are the texels of one
label (a source shot, lit or in its cast shadow). Across a region boundary the guidance is the
mean of the log differences of the sources that see both texels in the same light (the caller's
``guidance``), zero where none does.

The least-squares solution of all guidance differences is found in two steps that together
scale to full textures:

1. one log offset per region (per channel), from the boundary edges alone: a small graph
   Laplacian over the regions; the anchor keeps the texel-weighted mean of the offsets at zero,
   so the overall level stays the mean of the sources' log levels (the geometric mean of their
   exposures, weighted by the texels each gives);
2. the full-resolution Poisson equation in a band of ``band`` texels around the region
   boundaries, with the offset-corrected texels outside the band as Dirichlet values: it removes
   what a constant does not (vignetting, a shadow ratio that is not quite constant) near the
   seams, where it shows. A tiny screening term (SCREEN) keeps the system definite.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

FLOOR = 1.0 / 255.0     # added before the logarithm: black stays finite
SCREEN = 1e-6
BAND = 16               # texels on each side of a region boundary solved at full resolution


@dataclass
class Edges:
    """4-neighbour texel pairs (p, q) (flat indices, q right of or below p)."""

    p: np.ndarray
    q: np.ndarray


def neighbour_edges(label: np.ndarray, where: np.ndarray | None = None) -> Edges:
    """Every horizontal and vertical pair of texels with labels >= 0 (both in ``where`` when given)."""
    h, w = label.shape
    index = np.arange(h * w, dtype=np.int64).reshape(h, w)
    valid = label >= 0 if where is None else (label >= 0) & where
    right = valid[:, :-1] & valid[:, 1:]
    down = valid[:-1] & valid[1:]
    p = np.concatenate([index[:, :-1][right], index[:-1][down]])
    q = np.concatenate([index[:, 1:][right], index[1:][down]])
    return Edges(p, q)


def boundary_edges(label: np.ndarray) -> Edges:
    """The neighbour pairs whose labels differ (both >= 0)."""
    h, w = label.shape
    valid = label >= 0
    right = valid[:, :-1] & valid[:, 1:] & (label[:, :-1] != label[:, 1:])
    down = valid[:-1] & valid[1:] & (label[:-1] != label[1:])
    rows, columns = np.nonzero(right)
    p_right = rows.astype(np.int64) * w + columns
    rows, columns = np.nonzero(down)
    p_down = rows.astype(np.int64) * w + columns
    return Edges(np.r_[p_right, p_down], np.r_[p_right + 1, p_down + w])


def to_log(values: np.ndarray) -> np.ndarray:
    return np.log(values.astype(np.float32) + np.float32(FLOOR))


def from_log(values: np.ndarray) -> np.ndarray:
    return np.clip(np.exp(values) - np.float32(FLOOR), 0.0, 1.0)


def region_offsets(log_image: np.ndarray, label: np.ndarray, edges: Edges, guidance: np.ndarray,
                   flat_zone: np.ndarray | None = None) -> np.ndarray:
    """(H, W, C) float32 offset of every texel's region (step 1 of the module docstring); edges
    touching ``flat_zone`` texels say nothing about the offsets."""
    flat = label.ravel()
    channels = log_image.shape[-1]
    values = log_image.reshape(-1, channels)
    regions, inverse = np.unique(flat, return_inverse=True)
    inverse = inverse.ravel()
    used = regions >= 0
    count = len(regions)
    offsets = np.zeros((count, channels), np.float64)
    if flat_zone is not None and len(edges.p):
        keep = ~(flat_zone.ravel()[edges.p] | flat_zone.ravel()[edges.q])
        edges, guidance = Edges(edges.p[keep], edges.q[keep]), guidance[keep]
    if len(edges.p) and used.sum() > 1:
        a, b = inverse[edges.p], inverse[edges.q]
        # k_b - k_a should equal the guidance minus what the texels already differ by
        wanted = guidance - (values[edges.q] - values[edges.p])
        ones = np.ones(len(a))
        laplacian = sp.coo_matrix((np.r_[ones, ones, -ones, -ones], (np.r_[a, b, a, b], np.r_[a, b, b, a])),
                                  shape=(count, count)).tocsr()
        rhs = np.zeros((count, channels))
        np.add.at(rhs, b, wanted)
        np.subtract.at(rhs, a, wanted)
        areas = np.bincount(inverse, minlength=count).astype(np.float64) * used
        components, member = connected_components(laplacian != 0, directed=False)
        anchor = sp.coo_matrix((areas / areas.sum(), (member, np.arange(count))), shape=(components, count)).tocsr()
        system = (laplacian + anchor.T @ anchor * laplacian.diagonal().max()).toarray()
        system[~used, ~used] = 1.0
        offsets = np.linalg.lstsq(system, rhs, rcond=None)[0]
        # the anchor is soft: put each component's texel-weighted mean exactly at zero
        for c in range(components):
            inside = (member == c) & used
            if inside.any():
                offsets[inside] -= (areas[inside] @ offsets[inside]) / areas[inside].sum()
    offsets[~used] = 0.0
    return offsets[inverse].astype(np.float32).reshape(log_image.shape)


def poisson_blend(log_image: np.ndarray, label: np.ndarray, edges: Edges, guidance: np.ndarray,
                  band: int = BAND, flat_zone: np.ndarray | None = None) -> np.ndarray:
    """(H, W, C) float32 blended log image. ``log_image``: each texel's own source (log domain);
    ``label``: region per texel (-1: no source, left as it is); ``edges``: :func:`boundary_edges`
    of ``label`` with their (E, C) log ``guidance`` (q minus p); ``flat_zone``: (H, W) bool texels
    whose differences to their neighbours are not to be kept (guidance zero there: a blurred
    shadow edge)."""
    h, w, channels = log_image.shape
    out = log_image + region_offsets(log_image, label, edges, guidance, flat_zone)
    if not len(edges.p) or band <= 0:
        return out
    seam = np.zeros(h * w, np.uint8)
    seam[edges.p] = seam[edges.q] = 1
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (2 * band + 1, 2 * band + 1))
    inside = (cv2.dilate(seam.reshape(h, w), kernel) > 0) & (label >= 0)
    unknown = np.flatnonzero(inside.ravel())
    number = np.full(h * w, -1, np.int64)
    number[unknown] = np.arange(len(unknown))
    # every pair touching the band; guidance inside one region is the texels' own difference
    pairs = neighbour_edges(label, cv2.dilate(inside.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
    touches = inside.ravel()[pairs.p] | inside.ravel()[pairs.q]
    p, q = pairs.p[touches], pairs.q[touches]
    flat_out = out.reshape(-1, channels)
    wanted = flat_out[q] - flat_out[p]
    boundary = label.ravel()[p] != label.ravel()[q]
    if boundary.any():
        order = np.argsort(edges.p * (h * w) + edges.q)
        keys = edges.p[order] * (h * w) + edges.q[order]
        at = np.searchsorted(keys, p[boundary] * (h * w) + q[boundary])
        wanted[boundary] = guidance[order[at]]
    if flat_zone is not None:
        wanted[flat_zone.ravel()[p] | flat_zone.ravel()[q]] = 0.0
    a, b = number[p], number[q]
    n = len(unknown)
    rows, cols, data = [], [], []
    rhs = np.zeros((n, channels), np.float64)
    both = (a >= 0) & (b >= 0)
    rows += [a[both], b[both], a[both], b[both]]
    cols += [a[both], b[both], b[both], a[both]]
    data += [np.ones(both.sum()), np.ones(both.sum()), -np.ones(both.sum()), -np.ones(both.sum())]
    np.subtract.at(rhs, a[both], wanted[both])
    np.add.at(rhs, b[both], wanted[both])
    only_a = (a >= 0) & (b < 0)            # q fixed: u_a = u_q - g
    rows.append(a[only_a]); cols.append(a[only_a]); data.append(np.ones(only_a.sum()))
    np.add.at(rhs, a[only_a], flat_out[q[only_a]] - wanted[only_a])
    only_b = (a < 0) & (b >= 0)            # p fixed: u_b = u_p + g
    rows.append(b[only_b]); cols.append(b[only_b]); data.append(np.ones(only_b.sum()))
    np.add.at(rhs, b[only_b], flat_out[p[only_b]] + wanted[only_b])
    start = flat_out[unknown].astype(np.float64)
    rows.append(np.arange(n)); cols.append(np.arange(n)); data.append(np.full(n, SCREEN))
    rhs += SCREEN * start
    matrix = sp.coo_matrix((np.concatenate(data), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    flat_out[unknown] = solve_laplacian(matrix.tocsr(), rhs)
    return out


def solve_laplacian(matrix: sp.csr_matrix, rhs: np.ndarray) -> np.ndarray:
    """(n, C) solutions of one sparse symmetric positive definite system for C right-hand sides,
    by one sparse LU factorization (SuperLU, COLAMD ordering) shared by the channels. The band
    around the seams is a set of thin strips, whose factors fill in little: faster here than
    multigrid, whose setup alone (pyamg, a 3 M-unknown grid) took 21 s here."""
    return splu(matrix.tocsc(), permc_spec="COLAMD").solve(rhs)
