"""Polygon straightening of a noisy boundary ring (thesis section 5.4.2 and 5.4.3).

1. Smooth regions by forward search: from a vertex and its two ring neighbours,
   repeatedly add the nearby vertex with the smallest residual to the line
   fitted so far, until the region's diameter would exceed ``d_max``.
   p and q are neighbours when each lies in the other's region.
2. 2D normals: initialised by PCA of each region, oriented by the ring order,
   then smoothed by E1 = sum_N w_pq |n_p - n_q|^2 + lambda sum |n_p - n0_p|^2
   with w_pq = exp(-(theta_pq / sigma)^2), three re-weighted iterations.
3. Positions p' = p + t_p n_p minimising E2 = sum_N w_pq (|(p'-q').n_q|^2 +
   |(q'-p').n_p|^2) + mu sum t_p^2 (linear in t: one iteration).
4. Corners (section 5.4.3): vertices whose normal is nearly parallel to both
   ring neighbours' are edge vertices; runs of them give least-squares lines,
   successive lines meet at corners.  Isolated vertices (no neighbour) take no
   part.  A run is split where its normals have turned by more than "nearly
   parallel" (a rounded corner turns them a little per vertex), and collinear
   pieces join again before short ones are dropped.  The crossing of two lines
   is the corner as long as it lies within reach of the runs' ends and within
   d_max of the outline: the alpha shape rounds acute corners and cuts those
   the scanners saw thinly (eaves), so the crossing may lie off the outline.
   Where fewer than three runs exist (small or sparse components) or the
   smoothed outline strays more than d_max / 2 outside the lines' polygon, the
   corners come from a Douglas-Peucker simplification (tolerance d_max / 3)
   whose edges are refitted by least squares instead.  An outline dipping
   inside is a notch the polygon bridges: a scanner's gap at an edge.  Reflex
   corners whose outline dips along a circle while the edge goes on beside it
   are an occlusion hole's notch and go too (bridged_notches).
5. Once the corners are known (from either), each edge's line is fitted again
   to all of the smoothed ring along it (away from its rounded corners and
   notches and their shoulders, trimmed of outliers), and the corners move to
   the new crossings: noise breaks an edge into runs, and a short run's line
   is tilted.

Rings run with the region on their left (exterior counter-clockwise, holes
clockwise), so normals point out of the region.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sparse
from scipy.sparse.linalg import spsolve
import shapely
import shapely.geometry.polygon

MAX_WINDOW = 40
DEPARTURE = 0.5    # largest distance of the outline from the corner polygon, in d_max
MERGE_SPREAD = 2.5  # runs merge when one line fits them within this factor of their own spread
RUN_EXTENT = 1.5   # shortest run of edge vertices that makes an edge line, in d_max
CORNER_REACH = 3.0  # farthest a corner lies from the ends of its two runs, in their gap (>= d_max)
REFIT_ROUNDS = 5    # most trimmed refits of an edge line (the inliers repeat after two or three)
RIM_SPREAD = 1 / 6  # RMS distance of a hole's rim from its circle, in d_max (half the simplification's
                    # tolerance: the rim's chords stray up to a third of d_max from it)


@dataclass(frozen=True)
class StraightenSettings:
    d_max: float                 # smooth-region diameter: the smallest feature kept
    sigma_degrees: float = 20.0
    lam: float = 0.1
    mu: float = 0.1
    edge_degrees: float = 10.0   # "almost parallel" normals of an edge vertex
    iterations: int = 3


def straighten_ring(ring: np.ndarray, settings: StraightenSettings) -> np.ndarray | None:
    """Corners (k, 2) of the coarse polygon approximating the closed ring (V, 2), or None."""
    ring = _drop_repeats(np.asarray(ring, dtype=np.float64))
    if len(ring) < 4:
        return None
    regions, window = forward_search(ring, settings.d_max)
    pairs = neighbour_pairs(regions, window)
    normals0 = initial_normals(ring, regions, window)
    normals, weights = smooth_normals(normals0, pairs, settings)
    moved = smooth_positions(ring, normals, pairs, weights, settings.mu)
    isolated = np.ones(len(ring), dtype=bool)
    isolated[pairs.ravel()] = False
    corners = detect_corners(moved, normals, isolated, settings)
    if corners is None or len(corners) < 3 or _departure(corners, moved) > DEPARTURE * settings.d_max:
        # too few straight runs, or runs that miss part of the outline (a ragged stretch
        # without edge vertices): corners from a simplification of the smoothed ring
        corners = simplified_corners(moved, settings.d_max)
        if corners is None:
            return None
    # jogs and notches go before the refit, which would otherwise fit each side of them on its own
    corners = _clean(corners, settings.d_max)
    if corners is None:
        return None
    corners = _clean(bridged_notches(corners, moved, settings), settings.d_max)
    return None if corners is None else _clean(refit_edges(corners, moved, settings.d_max), settings.d_max)


def refit_edges(corners: np.ndarray, ring: np.ndarray, d_max: float) -> np.ndarray:
    """Corners where the lines fitted to every stretch of the ring along each edge cross.

    A run of edge vertices may cover only part of its edge (noise breaks the rest into pieces
    too short or too turned to count), and a short run's line is tilted by the noise. The
    thesis fits its lines to the edge vertices (5.4.3); once the corners are known, all of the
    smoothed ring along an edge, away from its rounded corners and the notches it bridges,
    belongs to that edge; where a notch is a hole's rim (on a circle), nor does the outline
    within d_max of it, where it leaves the edge for the rim.
    """
    count = len(corners)
    start, end = corners, np.roll(corners, -1, axis=0)
    along = end - start
    length = np.linalg.norm(along, axis=1)
    unit = along / np.maximum(length, 1e-12)[:, None]
    rel = ring[:, None] - start[None]                                   # (V, k, 2)
    t = np.einsum("vkj,kj->vk", rel, unit)
    outward = rel[..., 0] * unit[None, :, 1] - rel[..., 1] * unit[None, :, 0]   # counter-clockwise corners
    distance = np.where(t < 0, np.linalg.norm(rel, axis=2),
                        np.where(t > length, np.linalg.norm(ring[:, None] - end[None], axis=2), np.abs(outward)))
    nearest = np.argmin(distance, axis=1)
    step = np.median(np.linalg.norm(ring - np.roll(ring, 1, axis=0), axis=1))
    shoulder = int(min(MAX_WINDOW, np.ceil(d_max / max(step, 1e-12))))
    lines = []
    for k in range(count):
        margin = min(d_max / 2, length[k] / 4)       # the smooth regions round a corner this far
        # a notch, where the outline dips inside, is a scanner's gap the edge bridges (as in _departure)
        mine = (nearest == k) & (t[:, k] > margin) & (t[:, k] < length[k] - margin) \
            & (outward[:, k] >= -DEPARTURE * d_max) \
            & ~_widened(_rims((nearest == k) & (outward[:, k] < -d_max / 3), ring, d_max), shoulder)
        lines.append(_robust_line(ring[mine], unit[k]) if mine.sum() >= 3 else (start[k], unit[k]))
    refitted = corners.copy()
    for k in range(count):
        (ca, da), (cb, db) = lines[k - 1], lines[k]
        corner = _crossing(ca, da, cb, db)
        if corner is not None and np.linalg.norm(corner - corners[k]) <= d_max:
            refitted[k] = corner
    return refitted


def _widened(flags: np.ndarray, reach: int) -> np.ndarray:
    """(V,) ring flags, each set one also setting the ``reach`` vertices on either side of it."""
    reach = min(reach, (len(flags) - 1) // 2)
    padded = np.r_[flags[len(flags) - reach:], flags, flags[:reach]].astype(np.int64)
    total = np.r_[0, np.cumsum(padded)]
    return total[2 * reach + 1:] - total[:len(flags)] > 0


def _rims(notch: np.ndarray, ring: np.ndarray, d_max: float) -> np.ndarray:
    """(V,) the ``notch`` vertices of ``ring`` in runs that are an occlusion hole's rim (_is_rim)."""
    rims = np.zeros(len(ring), dtype=bool)
    if notch.all():
        return rims
    for run in _cyclic_runs(notch):
        rims[run] = _is_rim(ring[run], d_max)
    return rims


def _is_rim(points: np.ndarray, d_max: float) -> bool:
    """Whether (n, 2) vertices of an outline dipping inside an edge are an occlusion hole's rim:
    five or more (a circle's fit is then checked) on one circle within ``RIM_SPREAD`` x d_max."""
    return len(points) >= 5 and _circle_spread(points) <= RIM_SPREAD * d_max


def bridged_notches(corners: np.ndarray, ring: np.ndarray, settings: StraightenSettings) -> np.ndarray:
    """``corners`` (k, 2) less each run of reflex corners that is an occlusion hole's notch, the
    corners beside it moved onto the ring.

    Where the ball of an occluder's shadow cuts into a face at its edge, the outline (``ring``,
    (V, 2)) dips inside along the circle the ball leaves on the plane, and the simplification
    gives the dip chords that end in reflex corners; their lines meet the straight edges beside
    them beyond the face, at acute angles.  A notch is bridged when the outline along it lies on
    one circle (within ``RIM_SPREAD`` x d_max) and runs on along the bridge's line (within a third
    of d_max of it) for d_max or more beyond the rim: the face's edge goes on past the hole.  A
    real notch (a recess, a dormer at the eaves) has straight sides, a rounded corner no edge
    going on beside it.  Nor is a notch bridged where the hole took a corner of the face
    (_takes_a_corner): the bridge would cut the corner off.  (Beyond the thesis, whose scans had
    no occlusion holes at edges.)
    """
    corners = corners.copy()
    while len(corners) > 4:
        before = corners - np.roll(corners, 1, axis=0)
        after = np.roll(corners, -1, axis=0) - corners
        reflex = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0] < 0
        if not reflex.any() or reflex.all():
            break
        notch = next((run for run in _cyclic_runs(reflex)
                      if len(corners) - len(run) >= 3 and _is_hole_notch(corners, run, ring, settings)),
                     None)
        if notch is None:
            break
        # the corners beside the notch may be crossings with its chords' lines, beyond the face:
        # with the chords gone they go back onto the outline, and the refit crosses the bridge
        for k in (notch[0] - 1, notch[-1] + 1):
            k %= len(corners)
            corners[k] = ring[np.argmin(np.linalg.norm(ring - corners[k], axis=1))]
        corners = np.delete(corners, notch, axis=0)
    return corners


def _is_hole_notch(corners: np.ndarray, run: np.ndarray, ring: np.ndarray, settings: StraightenSettings) -> bool:
    """Whether the reflex corners ``run`` (indices into ``corners``) are a hole's notch (see
    bridged_notches): a circular rim between the convex corners beside them, the outline running
    on along the bridge's line beyond it."""
    d_max, count = settings.d_max, len(corners)
    origin = corners[(run[0] - 1) % count]
    bridge = corners[(run[-1] + 1) % count] - origin
    unit = bridge / max(np.linalg.norm(bridge), 1e-12)
    if _takes_a_corner(corners, run, unit, d_max):
        return False
    first = int(np.argmin(np.linalg.norm(ring - origin, axis=1)))
    last = int(np.argmin(np.linalg.norm(ring - corners[(run[-1] + 1) % count], axis=1)))
    span = np.arange(first, last if last > first else last + len(ring)) % len(ring)
    # the ring's vertices along the notch that dip inside the bridge by more than straightening's
    # tolerance: the rim, without the edge
    depth = _left_of(unit, ring - origin)
    rim = span[depth[span] > d_max / 3]
    if not _is_rim(ring[rim], d_max):
        return False
    # the outline along the bridge's line from either end of the rim on, as far as it stays on it
    on = np.abs(depth) <= d_max / 3
    carried = 0.0
    for end, step in ((rim[0], -1), (rim[-1], 1)):
        k = (end + step) % len(ring)
        for _ in range(len(ring)):
            if not on[k]:
                break
            carried = max(carried, abs((ring[k] - ring[end]) @ unit))
            k = (k + step) % len(ring)
    return carried >= d_max


def _takes_a_corner(corners: np.ndarray, run: np.ndarray, unit: np.ndarray, d_max: float) -> bool:
    """Whether the notch ``run`` (reflex corner indices) is where a hole took one of the face's
    corners: the lines of the edges before and after it cross beside the bridge (unit direction
    ``unit``), more than a third of d_max (straightening's tolerance) outside it.  The bridge would
    be a chord cutting the corner off, which no neighbouring face's edge follows; a notch within
    one straight edge has its neighbour edges' lines along the bridge or crossing on it (at a
    corner of the face the bridge ends in), or far beyond its ends (nearly parallel edges)."""
    count = len(corners)
    before, origin = corners[(run[0] - 2) % count], corners[(run[0] - 1) % count]
    after, beyond = corners[(run[-1] + 1) % count], corners[(run[-1] + 2) % count]
    incoming, outgoing = origin - before, beyond - after
    crossing = _crossing(origin, incoming / max(np.linalg.norm(incoming), 1e-12),
                         after, outgoing / max(np.linalg.norm(outgoing), 1e-12))
    if crossing is None:
        return False
    along = (crossing - origin) @ unit
    # beside the bridge, not far along the lines of nearly parallel edges
    return 0 <= along <= np.linalg.norm(after - origin) and -_left_of(unit, crossing - origin) > d_max / 3


def _left_of(unit: np.ndarray, rel: np.ndarray) -> np.ndarray:
    """Signed distance of offsets ``rel`` (..., 2) to the left of the direction ``unit`` (2,)."""
    return unit[0] * rel[..., 1] - unit[1] * rel[..., 0]


def _circle_spread(points: np.ndarray) -> float:
    """RMS distance of (n, 2) points from their algebraic least-squares circle (Kasa's fit)."""
    centre0 = points.mean(axis=0)
    rel = points - centre0
    system = np.column_stack([2 * rel, np.ones(len(rel))])
    solution, *_ = np.linalg.lstsq(system, (rel ** 2).sum(axis=1), rcond=None)
    centre = solution[:2]
    radius = np.sqrt(max(solution[2] + centre @ centre, 0.0))
    return float(np.sqrt(np.mean((np.linalg.norm(rel - centre, axis=1) - radius) ** 2)))


def _robust_line(points: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centre, unit direction along ``direction``) of the points' line, refitted without the
    points beyond 2.5 robust deviations (the rim of a notch, a stray bump) until they repeat."""
    centre, fitted = _principal_line(points, direction)
    keep = np.ones(len(points), bool)
    for _ in range(REFIT_ROUNDS):
        offset = (points - centre) @ np.array([-fitted[1], fitted[0]])
        inliers = np.abs(offset) <= 2.5 * 1.4826 * np.median(np.abs(offset[keep]))
        if inliers.sum() < 3 or (inliers == keep).all():
            break
        keep = inliers
        centre, fitted = _principal_line(points[keep], fitted)
    return centre, fitted


def _principal_line(points: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    return centre, vt[0] if vt[0] @ direction >= 0 else -vt[0]


def _crossing(ca: np.ndarray, da: np.ndarray, cb: np.ndarray, db: np.ndarray) -> np.ndarray | None:
    """Where the line through ``ca`` along ``da`` meets the one through ``cb`` along ``db``; None if parallel."""
    cross = da[0] * db[1] - da[1] * db[0]
    if abs(cross) < 1e-6:
        return None
    return ca + ((cb - ca)[0] * db[1] - (cb - ca)[1] * db[0]) / cross * da


def _departure(corners: np.ndarray, ring: np.ndarray) -> float:
    """How far the smoothed ring strays outside the polygon through ``corners``.

    Only outside: where the ring dips inside, the polygon bridges a notch without straight
    runs, the round gap a scanner left at an edge.  (A self-intersecting polygon has no
    inside; there every distance counts, and ``_clean`` repairs what passes.)
    """
    sample = ring[:: max(1, len(ring) // 400)]
    distance = shapely.distance(shapely.LinearRing(corners), shapely.points(sample))
    polygon = shapely.Polygon(corners)
    if polygon.is_valid:
        distance = np.where(shapely.contains_xy(polygon, sample[:, 0], sample[:, 1]), 0.0, distance)
    return float(distance.max())


def simplified_corners(ring: np.ndarray, d_max: float) -> np.ndarray | None:
    """Douglas-Peucker corners of the ring, each edge then refitted by least squares to its vertices."""
    simple = np.asarray(shapely.LinearRing(ring).simplify(d_max / 3).coords)[:-1]
    if len(simple) < 3:
        return None
    index = np.sort(np.unique(np.argmin(np.linalg.norm(ring[:, None] - simple[None], axis=2), axis=0)))
    # an edge shorter than the smallest feature is a rounded corner: its neighbours meet instead
    while len(index) > 3:
        lengths = np.linalg.norm(ring[np.roll(index, -1)] - ring[index], axis=1)
        shortest = int(np.argmin(lengths))
        if lengths[shortest] >= d_max:
            break
        index = np.delete(index, shortest)
    lines = []
    for a, b in zip(index, np.roll(index, -1)):
        span = np.arange(a, b if b > a else b + len(ring)) % len(ring)
        cut = len(span) // 10                   # the ends belong to the rounded corners
        inner = span[cut: len(span) - cut] if len(span) - 2 * cut >= 2 else np.r_[span, (span[-1] + 1) % len(ring)]
        lines.append(_fit_line(ring[inner]))
    corners = []
    for k, ((ca, da, _, last_a, _), (cb, db, first_b, _, _)) in enumerate(zip(lines, lines[1:] + lines[:1])):
        fallback = ring[index[(k + 1) % len(index)]]
        corner = _crossing(ca, da, cb, db)
        corners.append(corner if corner is not None and np.linalg.norm(corner - fallback) <= d_max else fallback)
    return np.array(corners)


def _clean(corners: np.ndarray, d_max: float) -> np.ndarray | None:
    """Drop jogs below the feature size and repair self-intersections near corners."""
    polygon = shapely.Polygon(corners)
    if not polygon.is_valid:
        parts = shapely.make_valid(polygon)
        parts = [g for g in getattr(parts, "geoms", [parts]) if isinstance(g, shapely.Polygon)]
        if not parts:
            return None
        polygon = max(parts, key=lambda g: g.area)
    polygon = polygon.simplify(d_max / 3, preserve_topology=True)
    if polygon.is_empty or not polygon.is_valid or polygon.area <= 0:
        return None
    ring = shapely.geometry.polygon.orient(polygon, 1.0).exterior.coords
    return np.asarray(ring)[:-1]


def _drop_repeats(ring: np.ndarray) -> np.ndarray:
    if len(ring) > 1 and np.allclose(ring[0], ring[-1]):
        ring = ring[:-1]
    step = np.linalg.norm(ring - np.roll(ring, 1, axis=0), axis=1)
    return ring[step > 0]


def forward_search(ring: np.ndarray, d_max: float) -> tuple[np.ndarray, np.ndarray]:
    """(V, M) membership of each vertex's smooth region over its ring window (V, M) of indices."""
    count = len(ring)
    spacing = np.median(np.linalg.norm(ring - np.roll(ring, 1, axis=0), axis=1))
    half = int(min(MAX_WINDOW, max(2, np.ceil(d_max / max(spacing, 1e-12))), (count - 1) // 2))
    offsets = np.arange(-half, half + 1)
    window = (np.arange(count)[:, None] + offsets) % count
    local = ring[window]                                          # (V, M, 2)
    reach = np.linalg.norm(local - ring[:, None], axis=2) <= d_max
    member = np.zeros(window.shape, dtype=bool)
    member[:, half - 1:half + 2] = True
    active = np.ones(count, dtype=bool)
    diameter = np.max(np.linalg.norm(local[:, half - 1:half + 2, None] - local[:, None, half - 1:half + 2], axis=3),
                      axis=(1, 2))
    for _ in range(len(offsets) - 3):
        if not active.any():
            break
        centre, normal = _line_fits(local, member)
        residual = np.abs(np.einsum("vmk,vk->vm", local - centre[:, None], normal))
        residual[member | ~reach] = np.inf
        pick = np.argmin(residual, axis=1)
        rows = np.arange(count)
        candidate = local[rows, pick]
        far = np.where(member, np.linalg.norm(local - candidate[:, None], axis=2), 0).max(axis=1)
        grows = active & np.isfinite(residual[rows, pick]) & (np.maximum(diameter, far) <= d_max)
        member[rows[grows], pick[grows]] = True
        diameter[grows] = np.maximum(diameter[grows], far[grows])
        active &= grows
    return member, window


def _line_fits(local: np.ndarray, member: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centroid (V, 2) and unit normal (V, 2) of the least-squares line through each region."""
    weight = member.astype(np.float64)
    centre = np.einsum("vm,vmk->vk", weight, local) / weight.sum(axis=1, keepdims=True)
    offset = (local - centre[:, None]) * weight[..., None]
    covariance = np.einsum("vmi,vmj->vij", offset, offset)
    _, vectors = np.linalg.eigh(covariance)
    return centre, vectors[:, :, 0]


def neighbour_pairs(member: np.ndarray, window: np.ndarray) -> np.ndarray:
    """(E, 2) unordered pairs p < q with q in Q_p and p in Q_q."""
    rows, cols = np.nonzero(member)
    p, q = rows, window[rows, cols]
    keep = p != q
    p, q = p[keep], q[keep]
    count = len(member)
    forward, backward = p * count + q, q * count + p   # (p, q) as one integer, and (q, p)
    mutual = np.unique(forward[(p < q) & np.isin(forward, backward)])
    return np.column_stack([mutual // count, mutual % count]).astype(np.int64).reshape(-1, 2)


def initial_normals(ring: np.ndarray, member: np.ndarray, window: np.ndarray) -> np.ndarray:
    """PCA normals of the smooth regions, pointing to the right of the ring's direction."""
    _, normal = _line_fits(ring[window], member)
    tangent = np.roll(ring, -1, axis=0) - np.roll(ring, 1, axis=0)
    right = np.column_stack([tangent[:, 1], -tangent[:, 0]])
    flip = np.einsum("ij,ij->i", normal, right) < 0
    normal[flip] *= -1
    return normal


def _weights(normals: np.ndarray, pairs: np.ndarray, sigma: float) -> np.ndarray:
    cosine = np.clip(np.einsum("ij,ij->i", normals[pairs[:, 0]], normals[pairs[:, 1]]), -1, 1)
    return np.exp(-(np.arccos(cosine) / sigma) ** 2)


def smooth_normals(normals0: np.ndarray, pairs: np.ndarray, settings: StraightenSettings
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Minimise E1 by re-weighted least squares; returns normals and the final pair weights."""
    count = len(normals0)
    sigma = np.radians(settings.sigma_degrees)
    normals = normals0.copy()
    weights = _weights(normals, pairs, sigma)
    rows, cols = np.r_[pairs[:, 0], pairs[:, 1]], np.r_[pairs[:, 1], pairs[:, 0]]
    diagonal = np.arange(count)
    for _ in range(settings.iterations):
        # L + lambda I, L = D - W the weighted graph Laplacian, assembled in one step
        degree = np.bincount(rows, weights=np.r_[weights, weights], minlength=count)
        system = sparse.coo_matrix((np.r_[-weights, -weights, degree + settings.lam],
                                    (np.r_[rows, diagonal], np.r_[cols, diagonal])), shape=(count, count)).tocsc()
        solved = np.column_stack([spsolve(system, settings.lam * normals0[:, k]) for k in range(2)])
        length = np.linalg.norm(solved, axis=1, keepdims=True)
        normals = np.where(length > 0, solved / np.maximum(length, 1e-300), normals0)
        weights = _weights(normals, pairs, sigma)
    return normals, weights


def smooth_positions(ring: np.ndarray, normals: np.ndarray, pairs: np.ndarray, weights: np.ndarray,
                     mu: float) -> np.ndarray:
    """Minimise E2 over displacements along the normals; returns the moved vertices."""
    count = len(ring)
    p, q = pairs[:, 0], pairs[:, 1]
    root = np.sqrt(weights)
    dot = np.einsum("ij,ij->i", normals[p], normals[q])
    edges = len(pairs)
    # residual 1: (p - q).n_q + t_p (n_p.n_q) - t_q ; residual 2: (q - p).n_p + t_q (n_p.n_q) - t_p
    rows = np.r_[np.arange(edges), np.arange(edges), edges + np.arange(edges), edges + np.arange(edges),
                 2 * edges + np.arange(count)]
    cols = np.r_[p, q, q, p, np.arange(count)]
    values = np.r_[root * dot, -root, root * dot, -root, np.full(count, np.sqrt(mu))]
    a = sparse.csr_matrix((values, (rows, cols)), shape=(2 * edges + count, count))
    c = np.r_[root * np.einsum("ij,ij->i", ring[p] - ring[q], normals[q]),
              root * np.einsum("ij,ij->i", ring[q] - ring[p], normals[p]), np.zeros(count)]
    t = spsolve((a.T @ a).tocsc(), -(a.T @ c))
    return ring + t[:, None] * normals


def detect_corners(points: np.ndarray, normals: np.ndarray, isolated: np.ndarray,
                   settings: StraightenSettings) -> np.ndarray | None:
    """Intersections of the least-squares lines through successive runs of edge vertices."""
    parallel = np.cos(np.radians(settings.edge_degrees))
    before = np.einsum("ij,ij->i", normals, np.roll(normals, 1, axis=0)) >= parallel
    after = np.einsum("ij,ij->i", normals, np.roll(normals, -1, axis=0)) >= parallel
    edge = before & after & ~isolated
    runs = [piece for run in _cyclic_runs(edge) for piece in _split_at_turns(run, normals, parallel)]
    # pieces of one edge broken by a notch of the outline join before short pieces are dropped
    lines = _merge_collinear([_fit_line(points[run]) for run in runs if len(run) >= 3], settings)
    lines = [line for line in lines if np.linalg.norm(line[3] - line[2]) >= settings.d_max * RUN_EXTENT]
    if len(lines) < 3:
        return None
    outline = shapely.LinearRing(points)
    corners = []
    for (ca, da, first_a, last_a), (cb, db, first_b, _) in zip(lines, lines[1:] + lines[:1]):
        cross = da[0] * db[1] - da[1] * db[0]
        if abs(cross) < np.sin(np.radians(settings.edge_degrees)):
            corners += [last_a, first_b]            # a step between parallel edges
            continue
        corner = _crossing(ca, da, cb, db)
        gap = max(float(np.linalg.norm(first_b - last_a)), settings.d_max)
        reach = max(np.linalg.norm(corner - last_a), np.linalg.norm(corner - first_b))
        if reach > CORNER_REACH * gap or outline.distance(shapely.Point(corner)) > settings.d_max:
            # the lines meet far beyond the gap between the runs or far from the outline (an
            # edge between them too short or ragged for a run): the corner is where the runs end
            corners.append((last_a + first_b) / 2)
        else:
            # the crossing is the corner even a little off the outline: the alpha shape rounds
            # acute corners and cuts those the scanners saw thinly (up to d_max deep)
            corners.append(corner)
    return np.array(corners)


def _split_at_turns(run: np.ndarray, normals: np.ndarray, parallel: float) -> list[np.ndarray]:
    """Pieces of a run of edge vertices along which the normal stays near the piece's mean normal.

    Neighbouring normals of a rounded corner each differ by a few degrees only, so a run of
    edge vertices can sweep round it; a piece ends where its normals have turned by more than
    "almost parallel".
    """
    pieces, start, total = [], 0, normals[run[0]].copy()
    for k in range(1, len(run)):
        if normals[run[k]] @ total < parallel * np.linalg.norm(total):
            pieces.append(run[start:k])
            start, total = k, normals[run[k]].copy()
        else:
            total += normals[run[k]]
    pieces.append(run[start:])
    return pieces


def _cyclic_runs(flags: np.ndarray) -> list[np.ndarray]:
    count = len(flags)
    if flags.all():
        return [np.arange(count)]
    start = int(np.flatnonzero(~flags)[0])
    order = (np.arange(count) + start) % count
    runs, current = [], []
    for index in order:
        if flags[index]:
            current.append(index)
        elif current:
            runs.append(np.array(current))
            current = []
    if current:
        runs.append(np.array(current))
    return runs


def _fit_line(points: np.ndarray):
    """(centre, unit direction along the run, first and last vertex projected onto the line)."""
    centre, direction = _principal_line(points, points[-1] - points[0])
    project = lambda x: centre + ((x - centre) @ direction) * direction
    return centre, direction, project(points[0]), project(points[-1]), points


def _spread(line) -> float:
    """RMS distance of a run's vertices from its line."""
    centre, direction, _, _, points = line
    across = np.array([-direction[1], direction[0]])
    return float(np.sqrt(np.mean(((points - centre) @ across) ** 2)))


def _merge_collinear(lines, settings):
    """Join successive runs that lie on one line (a run broken by noise); drop the point lists."""
    parallel = np.cos(np.radians(settings.edge_degrees))
    merged = list(lines)
    changed = True
    while changed and len(merged) > 3:
        changed = False
        for i in range(len(merged)):
            a, b = merged[i], merged[(i + 1) % len(merged)]
            joined = _fit_line(np.vstack([a[4], b[4]]))
            # one line only if it fits both runs about as well as each run's own line
            if a[1] @ b[1] >= parallel and _spread(joined) <= MERGE_SPREAD * max(_spread(a), _spread(b), 1e-9):
                j = (i + 1) % len(merged)
                merged[i] = joined
                del merged[j]
                changed = True
                break
    return [line[:4] for line in merged]
