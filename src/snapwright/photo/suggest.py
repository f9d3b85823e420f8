"""Polygon suggestions in a neighbouring shot (thesis 6.5.2, figure 6.4).

A polygon sketched (and snapped) in one shot is projected into a neighbouring shot through a
provisional 3D position, then repositioned on the target photo's LSD segments:

1. each edge gets a normalised colour histogram of two thin bands along it in the source photo,
   one inside the polygon and one outside (per channel, ``bins`` bins per band, each band's
   histogram summing to one; luminance only when either photo is grey);
2. target segments of about the projected edge's direction and length get the same histograms
   (the inside band on the same side as for the projected edge); their Bhattacharyya distance to
   the source edge's histogram says how alike they are;
3. the edge with the best match is the starting point (best edge first): every target segment
   that matches it well is a hypothesis, placing the projected polygon by the translation that
   puts the edge on the segment's line with the midpoints aligned across;
4. the adjacent edges follow: the first of them with a well-matching parallel segment near its
   placed position fixes the shift along the first edge; the placed polygon is then snapped to the
   target's segments (:func:`snapwright.photo.sketch.snap_sketch`, its default reach), and while
   some but not all edges snap, moved by the mean displacement of its corners and snapped again
   (twice at most);
5. the finish, a short-range snap (2 px by default, so that the inner frame and glass lines a few
   pixels inside a window's outline do not pull it in): with 3D corners on the polygon's plane
   (``on_plane``) the projection's shape is right, so it is the placed polygon moved by the mean
   displacement of step 4 that is snapped, and the plain projection is a hypothesis of its own;
   with a stand-in plane facing the source shot the outline of step 4 is refined;
6. every plausible placement (repeated windows give several) is kept, ranked by colour match,
   share of snapped edges and closeness to the projection; near-duplicates are merged;
7. the placements kept are refined on the target photo (``refine``, beyond the thesis, which
   snaps to segments only): the same short-range snap with the photo, whose lines move onto the
   photo's intensity steps (:mod:`snapwright.photo.sketch`, passes 1 and 3: the outermost nested
   step within the 2 px band, a step found on the photo for an edge without a segment), then rated
   and ranked again. Measured on the windows of three synthetic networks (gable seeds 1 and 2, hip
   seed 1; 640 x 480, each window on its true wall plane, suggested in every other shot that sees
   it whole, 96 pairs): the top suggestion within 2 px in 75 of 96 pairs before, 79 after; the
   median corner error of the correct top suggestions 0.45 / 0.42 / 0.51 px before, 0.35 / 0.33 /
   0.36 px after. Refining every hypothesis before the merge instead: no better (77 of 96), at
   twice the time; with the neighbours' step ends of the sketch's pass 2 as well: 9 of the front's
   14 pairs instead of 13 (that pass moves an edge by up to a fifth of the window).
   Most pairs still missed find no placement at all: views far apart, in which the window's
   reveals and lighting differ, fail the colour match.

The histograms are soft: each sample is split between the two bins whose centres it lies between,
so that a colour near a bin boundary (shifted a little by the other shot's lighting) does not
move its whole weight to the neighbouring bin.

The repositioning is a translation in the image plus the final snap: the projection already carries
the perspective, and what an unknown depth gets wrong between neighbouring shots is mostly a shift.
That holds for a polygon on its plane (:func:`provisional_corners` with a ``plane``); a stand-in
plane facing the source shot also gets the shape of an obliquely seen polygon wrong (edges rotated
and shrunk in the neighbour shot), which the placing snap can only partly make up for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from snapwright.errors import SnapwrightError
from snapwright.photo.network import Shot
from snapwright.photo.single_shot import lift_to_plane
from snapwright.photo.sketch import PreparedSegments, check_sketch, prepare_segments, snap_sketch


@dataclass(frozen=True)
class Suggestion:
    """A placement of the polygon in the target shot: ``corners`` (K, 2) pixels, ``score`` in
    [0, 1] (higher is better), ``colour`` the mean histogram similarity of its edges, ``snapped``
    (K,) edges snapped in the target, ``shift`` pixels from the plain projection."""

    corners: np.ndarray
    score: float
    colour: float
    snapped: np.ndarray
    shift: float


def _colour(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.ndim == 2:
        image = image[:, :, None]
    if image.ndim != 3 or image.shape[2] not in (1, 3, 4) or min(image.shape[:2]) < 2:
        raise SnapwrightError(f"expected an (H, W) or (H, W, 3|4) image, got shape {image.shape}", "image")
    return image[:, :, :3] if image.shape[2] == 4 else image


def _band_histograms(image: np.ndarray, a: np.ndarray, b: np.ndarray, inside: np.ndarray, band: np.ndarray,
                     bins: int, grey: bool, samples: int = 24) -> np.ndarray:
    """(E, 2 * C * bins) histograms of the inside and outside bands along edges a -> b (E, 2) each;
    ``inside`` (E, 2) unit normals pointing into the polygon, ``band`` (E,) band widths in pixels;
    ``grey``: one luminance channel (BGR samples are converted), else the image's three."""
    height, width = image.shape[:2]
    channels = 1 if grey else image.shape[2]
    along = np.linspace(0.1, 0.9, samples)
    depth = np.array([0.35, 0.7, 1.05])                              # fractions of the band width
    base = a[:, None, :] + (b - a)[:, None, :] * along[None, :, None]          # (E, S, 2)
    out = np.zeros((len(a), 2, channels, bins))
    for side, sign in enumerate((1.0, -1.0)):
        offsets = sign * band[:, None, None] * depth[None, :, None]            # (E, D, 1)
        points = base[:, :, None, :] + inside[:, None, None, :] * offsets[:, None, :, :]   # (E, S, D, 2)
        x = np.clip(np.floor(points[..., 0]).astype(np.int64), 0, width - 1)  # network pixels: centre 0.5
        y = np.clip(np.floor(points[..., 1]).astype(np.int64), 0, height - 1)
        sampled = image[y, x].reshape(len(a), -1, image.shape[2]).astype(np.float64)
        if grey and image.shape[2] == 3:
            sampled = sampled @ np.array([[0.114], [0.587], [0.299]])           # BGR to luminance
        # soft binning: each sample split between the two bins whose centres it lies between
        position = np.clip(sampled, 0, 255) * (bins / 256.0) - 0.5             # (E, S*D, C) in bin units
        low = np.floor(position)
        upper = position - low
        low = low.astype(np.int64)
        high = np.minimum(low + 1, bins - 1)
        low = np.maximum(low, 0)
        rows = bins * np.arange(len(a))[:, None]
        for c in range(channels):
            weights = np.bincount((low[:, :, c] + rows).ravel(), (1.0 - upper[:, :, c]).ravel(),
                                  minlength=bins * len(a))
            weights += np.bincount((high[:, :, c] + rows).ravel(), upper[:, :, c].ravel(), minlength=bins * len(a))
            out[:, side, c] = weights.reshape(len(a), bins)
    out /= np.maximum(out.sum(axis=3, keepdims=True), 1e-12)
    return out.reshape(len(a), -1) / (2 * channels)                 # each row sums to one


def _similarity(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Bhattacharyya coefficients (1 = equal) between rows of (A, H) and (B, H) histograms."""
    return np.sqrt(first) @ np.sqrt(second).T


def provisional_corners(shot: Shot, polygon: np.ndarray, depth: float | None = None, *, plane=None) -> np.ndarray:
    """(K, 3) corners of ``polygon`` for projecting it into neighbouring shots: on ``plane`` when
    given (a :class:`snapwright.model.Plane` or (4,) nx ny nz d: an existing polygon's plane, or that
    of a segment :func:`snapwright.photo.single_shot.score_segments` rates for the sketch), else at camera depth ``depth`` on a plane facing the shot (e.g. the median
    depth of the points it covers), a stand-in whose projection is off in shape where the polygon is
    seen obliquely. Pass ``on_plane=True`` to :func:`suggest_polygons` for corners on a plane."""
    corners = check_sketch(polygon, "polygon")
    if plane is not None:
        return lift_to_plane(shot, corners, plane)
    if depth is None:
        raise SnapwrightError("give a depth or a plane", "depth")
    if not depth > 0:
        raise SnapwrightError(f"must be positive, got {depth}", "depth")
    rays = shot.ray(corners)
    return shot.center + rays * (depth / (rays @ shot.direction))[:, None]


def suggest_polygons(source: Shot, source_image: np.ndarray, polygon: np.ndarray, corners3d: np.ndarray,
                     target: Shot, target_image: np.ndarray, target_segments: np.ndarray | PreparedSegments, *,
                     bins: int = 8, min_similarity: float = 0.7, angle_tolerance: float = 12.0,
                     max_candidates: int = 12, distance_tolerance: float = 2.0,
                     placement_tolerance: float | None = None, on_plane: bool = False,
                     min_snapped: float = 0.5, refine: bool = True) -> list[Suggestion]:
    """Placements of ``polygon`` (K, 2 pixels of ``source``; ``corners3d`` (K, 3) its provisional
    3D corners) in ``target``, best first; an empty list when nothing plausible is found (the user
    skips the shot). ``min_similarity`` is the smallest Bhattacharyya coefficient of a matching
    edge; ``placement_tolerance`` (pixels) is that of the snap that places a hypothesis, by default
    that of :func:`snap_sketch` for the target image, ``distance_tolerance`` (pixels) that of the
    short-range snap that finishes it; a placement with fewer than ``min_snapped`` of its edges
    snapped there is dropped. ``on_plane``: ``corners3d`` lie on the polygon's plane (an existing
    polygon's or one found in the cloud, see :func:`provisional_corners`), so the projection's shape
    is trusted: the plain projection is a hypothesis too, and placements keep its shape (moved by
    the placing snap's mean shift only) before the short-range snap; else (a stand-in plane facing
    the source shot) the placing snap's outline is kept and refined. ``refine``: the placements
    kept are refined on ``target_image`` (step 7 of the module docstring)."""
    polygon = check_sketch(polygon, "polygon")
    corners3d = np.asarray(corners3d, dtype=np.float64).reshape(-1, 3)
    if len(corners3d) != len(polygon):
        raise SnapwrightError(f"{len(corners3d)} 3D corners for {len(polygon)} pixel corners", "corners3d")
    source_image, target_image = _colour(source_image), _colour(target_image)
    projected, depth = target.project(corners3d)
    if np.any(depth <= 0):
        raise SnapwrightError("the polygon lies behind the target shot", f"shot {target.name}")
    size = (target_image.shape[1], target_image.shape[0])
    if projected[:, 0].max() < 0 or projected[:, 0].min() > size[0] or \
            projected[:, 1].max() < 0 or projected[:, 1].min() > size[1]:
        return []
    prepared = prepare_segments(target_segments)
    count = len(polygon)
    sign = 1.0 if _area(polygon) > 0 else -1.0          # positive shoelace area: the left normal points inside

    def edges(corners: np.ndarray, orientation: float):
        a, b = corners, np.roll(corners, -1, axis=0)
        d = (b - a) / np.linalg.norm(b - a, axis=1, keepdims=True)
        inside = orientation * np.column_stack([-d[:, 1], d[:, 0]])
        return a, b, d, inside

    a_s, b_s, _, in_s = edges(polygon, sign)
    band_s = np.maximum(3.0, 0.06 * np.linalg.norm(b_s - a_s, axis=1))
    grey = source_image.shape[2] == 1 or target_image.shape[2] == 1
    source_hist = _band_histograms(source_image, a_s, b_s, in_s, band_s, bins, grey)

    target_sign = 1.0 if _area(projected) > 0 else -1.0
    a_p, b_p, d_p, in_p = edges(projected, target_sign)
    length_p = np.linalg.norm(b_p - a_p, axis=1)
    scale = float(np.max(np.ptp(projected, axis=0)))
    sin_tol = np.sin(np.radians(angle_tolerance))

    # per edge: target segments of its direction and at least a third of its length, with histograms
    matches: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for i in range(count):
        parallel = np.abs(prepared.direction @ np.array([-d_p[i, 1], d_p[i, 0]])) <= sin_tol
        rows = np.flatnonzero(parallel & (prepared.length >= length_p[i] / 3) & (prepared.length <= 2.0 * length_p[i]))
        if len(rows) == 0:
            matches.append((rows, np.zeros(0), np.zeros((0, 2))))
            continue
        start, end = prepared.start[rows].copy(), prepared.end[rows].copy()
        flip = prepared.direction[rows] @ d_p[i] < 0
        start[flip], end[flip] = prepared.end[rows][flip], prepared.start[rows][flip]
        direction = (end - start) / np.linalg.norm(end - start, axis=1, keepdims=True)
        inside = target_sign * np.column_stack([-direction[:, 1], direction[:, 0]])
        band = np.maximum(3.0, 0.06 * length_p[i]) * np.ones(len(rows))
        hist = _band_histograms(target_image, start, end, inside, band, bins, grey)
        similarity = _similarity(source_hist[i:i + 1], hist)[0]
        good = similarity >= min_similarity
        matches.append((rows[good], similarity[good], 0.5 * (start + end)[good]))

    # best edge first: the one whose best match is most alike
    best_of = np.array([m[1].max() if len(m[1]) else -1.0 for m in matches])
    first = int(np.argmax(best_of))
    rows, similarity, middles = matches[first]
    order = np.argsort(-similarity)[:max(4 * max_candidates, 16)] if best_of.max() >= 0 else []
    normal_first = np.array([-d_p[first, 1], d_p[first, 0]])
    mid_first = 0.5 * (a_p[first] + b_p[first])
    sigma = max(scale, 1.0)

    suggestions: list[Suggestion] = []
    for k in ([None] if on_plane else []) + list(order):     # None: the plain projection
        if k is None:
            snapped = snap_sketch(projected, prepared, size, distance_tolerance=distance_tolerance)
            suggestions.append(_rated(snapped, projected, target_image, source_hist, edges, target_sign,
                                      length_p, bins, grey, sigma))
            continue
        across = (middles[k] - mid_first) @ normal_first
        along = (middles[k] - mid_first) @ d_p[first]
        shift = across * normal_first + along * d_p[first]
        # adjacent edges, step by step: each moved onto its nearest well-matching parallel segment
        for step in (1, -1):
            j = (first + step) % count
            rows_j, sim_j, mids_j = matches[j]
            if len(rows_j) == 0:
                continue
            normal_j = np.array([-d_p[j, 1], d_p[j, 0]])
            placed_mid = 0.5 * (a_p[j] + b_p[j]) + shift
            offset = (mids_j - placed_mid) @ normal_j
            near = np.abs(offset) <= 0.25 * sigma
            if not near.any():
                continue
            pick = np.flatnonzero(near)[np.argmin(np.abs(offset[near]))]
            slant = float(normal_j @ d_p[first])
            if abs(slant) > 0.3:               # keep the first edge's line: slide along it only
                shift = shift + (offset[pick] / slant) * d_p[first]
                break
        placed = projected + shift
        snapped = snap_sketch(placed, prepared, size, distance_tolerance=placement_tolerance)
        for _ in range(2):                      # an edge left behind: move by what the others moved, again
            if snapped.snapped.all() or not snapped.snapped.any():
                break
            placed = placed + (snapped.corners - placed).mean(axis=0)
            snapped = snap_sketch(placed, prepared, size, distance_tolerance=placement_tolerance)
        if not _proper(snapped.corners):      # the snap folded the placement: no hypothesis
            continue
        if on_plane:        # the projection's shape is right: moved by the wide snap's mean shift only
            if snapped.snapped.any():
                placed = placed + (snapped.corners - placed).mean(axis=0)
            snapped = snap_sketch(placed, prepared, size, distance_tolerance=distance_tolerance)
        elif snapped.snapped.any():         # the wide snap's outline, refined at short range
            fine = snap_sketch(snapped.corners, prepared, size, distance_tolerance=distance_tolerance)
            snapped = fine if fine.snapped.sum() >= snapped.snapped.sum() else snapped
        suggestions.append(_rated(snapped, projected, target_image, source_hist, edges, target_sign,
                                  length_p, bins, grey, sigma))

    # merge near-duplicates (the same window reached from different segments), best first
    suggestions.sort(key=lambda s: -s.score)
    kept: list[Suggestion] = []
    for candidate in suggestions:
        if candidate.colour < min_similarity or candidate.snapped.mean() < min_snapped:
            continue
        if all(np.max(np.hypot(*(candidate.corners - other.corners).T)) > 0.1 * sigma for other in kept):
            kept.append(candidate)
        if len(kept) == max_candidates:
            break
    if refine:
        # the placements kept, their edges moved onto the target photo's steps by the same
        # short-range snap (photo/sketch.py's refinement; an edge no segment matched is found
        # on the photo), rated and ranked again
        kept = [_rated(snap_sketch(candidate.corners, prepared, size, distance_tolerance=distance_tolerance,
                                   image=target_image), projected, target_image, source_hist, edges, target_sign,
                       length_p, bins, grey, sigma) for candidate in kept]
        kept.sort(key=lambda s: -s.score)
    return kept


def _rated(snapped, projected, target_image, source_hist, edges, target_sign, length_p, bins, grey,
           sigma) -> Suggestion:
    """A snapped placement as a suggestion: its edges' colour match to the source polygon's, the
    share of snapped edges and the distance from the projection make its score."""
    a_t, b_t, _, in_t = edges(snapped.corners, target_sign)
    hist_t = _band_histograms(target_image, a_t, b_t, in_t, np.maximum(3.0, 0.06 * length_p), bins, grey)
    colour = float(np.mean(np.sum(np.sqrt(hist_t * source_hist), axis=1)))
    moved = float(np.hypot(*(snapped.corners - projected).mean(axis=0)))
    score = colour * (0.5 + 0.5 * snapped.snapped.mean()) * float(np.exp(-(moved / sigma) ** 2))
    return Suggestion(snapped.corners, score, colour, snapped.snapped, moved)


def _proper(corners: np.ndarray) -> bool:
    """Whether the corners still make a polygon (three distinct corners enclosing an area)."""
    try:
        check_sketch(corners, "placement")
    except SnapwrightError:
        return False
    return True


def _area(corners: np.ndarray) -> float:
    x, y = corners[:, 0], corners[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
