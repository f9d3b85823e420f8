"""3D from a single shot (thesis 6.4.2 and 6.4.3): the plane a sketched polygon was drawn on, chosen
among the planar segments of the cloud by the heuristic h = m r / n, and the polygon lifted onto a
plane by intersecting the rays through its corners with it.

For segment s with n points: m is how many of them project inside the polygon and lie in front of
the camera; r in [0, 1] is the share of the polygon covered when every point of the segment is drawn
as a disc (a splat) whose world radius is the segment's mean nearest-neighbour distance q, seen at
the point's depth (radius f q / depth pixels). h is 0 for a segment the polygon does not see. The
cover is rasterised on a grid over the polygon's bounding box with cells about a third of the
segment's mean splat radius (at most ``raster`` cells along the longer side, at least 16); a cell
is covered when the splat of the nearest occupied cell reaches its centre (OpenCV's distance
transform with labels, so splats of every size are drawn in one pass).

Departure: points hidden behind nearer points of the cloud (more than three spacings plus 1% of
the depth behind the nearest point within two splat radii) are left out of m and of the splats;
the thesis counts every point that projects inside. On a synthetic photo network the ground and the far walls
seen "through" a facade with holes otherwise out-score the facade's own segment. Likewise segments
whose (outward) plane faces away from the camera are skipped: on a synthetic network the back
wall, seen through a featureless gable end that has no points at all, was the best "candidate".

The thesis tests every segment; here a segment is skipped first when the projection of its
bounding box misses the polygon's (the culling step the thesis suggests; for cameras with lens
distortion the box's projected corners are an approximation of its outline).

Inputs are the arrays of a reconstruction (:class:`snapwright.recon.pipeline.Reconstruction`:
``segments`` labels and ``planes``) so a project's stored cloud works as it is; prepare them once
with :func:`prepare_segment_cloud` when scoring many sketches.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np
from scipy.spatial import cKDTree

from snapwright.errors import SnapwrightError
from snapwright.photo.network import Shot
from snapwright.photo.sketch import check_sketch

#: default acceptance threshold on h (adjustable everywhere it is used): a window sketched on a
#: uniformly sampled facade 15 times its area scores about 0.04
DEFAULT_THRESHOLD = 0.02


def plane_array(planes) -> np.ndarray:
    """(S, 4) rows nx ny nz d (unit normal, n . x = d) of :class:`snapwright.model.Plane` objects, of
    (4,) rows, or of an (S, 4) array."""
    if isinstance(planes, np.ndarray) and planes.dtype != object:
        rows = np.asarray(planes, dtype=np.float64).reshape(-1, 4)
    else:
        rows = np.array([[*p.normal, p.offset] if hasattr(p, "normal") else list(p) for p in planes],
                        dtype=np.float64).reshape(-1, 4)
    norms = np.linalg.norm(rows[:, :3], axis=1)
    if not np.all(np.isfinite(rows)) or np.any(norms < 1e-12):
        raise SnapwrightError("a plane has a zero or non-finite normal", "planes")
    return rows / norms[:, None]


@dataclass(frozen=True)
class SegmentCloud:
    """The points of the planar segments grouped by segment, with per-segment data.

    ``points`` (M, 3) the labelled points sorted by segment; ``starts`` (S + 1,) where each
    segment's points begin; ``sizes`` (S,) n; ``spacing`` (S,) mean nearest-neighbour distance q
    (world units; 0 for a segment of fewer than 2 points); ``planes`` (S, 4); ``boxes`` (S, 2, 3)
    min and max corners."""

    points: np.ndarray
    starts: np.ndarray
    sizes: np.ndarray
    spacing: np.ndarray
    planes: np.ndarray
    boxes: np.ndarray

    @property
    def count(self) -> int:
        return len(self.sizes)

    @cached_property
    def centre(self) -> np.ndarray:
        """(3,) the points' mean: :attr:`columns` are relative to it."""
        return self.points.mean(axis=0) if len(self.points) else np.zeros(3)

    @cached_property
    def columns(self) -> np.ndarray:
        """(3, M) float32 rows of the points' x, y and z relative to :attr:`centre`, contiguous:
        projecting them is three passes over contiguous rows of half the bytes (relative to the
        centre float32 keeps well under a millimetre over a kilometre)."""
        return np.ascontiguousarray((self.points - self.centre).T, dtype=np.float32)


def prepare_segment_cloud(points: np.ndarray, labels: np.ndarray, planes) -> SegmentCloud:
    """Group (N, 3) ``points`` by their (N,) segment ``labels`` (-1 or any negative: unclaimed,
    ignored); segment s has plane ``planes[s]`` (see :func:`plane_array`)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    labels = np.asarray(labels).reshape(-1)
    if len(labels) != len(points):
        raise SnapwrightError(f"{len(labels)} labels for {len(points)} points", "labels")
    rows = plane_array(planes)
    if labels.size and labels.max(initial=-1) >= len(rows):
        raise SnapwrightError(f"label {int(labels.max())} has no plane ({len(rows)} planes)", "labels")
    claimed = np.flatnonzero(labels >= 0)
    order = claimed[np.argsort(labels[claimed], kind="stable")]
    sorted_points = points[order]
    if not np.all(np.isfinite(sorted_points)):
        raise SnapwrightError("the cloud has NaN or infinite coordinates", "points")
    sizes = np.bincount(labels[order].astype(np.int64), minlength=len(rows)) if len(order) else np.zeros(len(rows), np.int64)
    starts = np.concatenate([[0], np.cumsum(sizes)])
    spacing = np.zeros(len(rows))
    boxes = np.zeros((len(rows), 2, 3))
    for s in range(len(rows)):
        chunk = sorted_points[starts[s]:starts[s + 1]]
        if len(chunk) == 0:
            continue
        boxes[s] = chunk.min(axis=0), chunk.max(axis=0)
        if len(chunk) >= 2:
            distances, _ = cKDTree(chunk).query(chunk, k=2)
            spacing[s] = float(distances[:, 1].mean())
    return SegmentCloud(sorted_points, starts, sizes.astype(np.int64), spacing, rows, boxes)


@dataclass(frozen=True)
class SegmentScores:
    """Per segment (S,): ``h`` the heuristic, ``m`` points inside, ``n`` segment size, ``r`` fill
    ratio; ``threshold`` the acceptance threshold; ``candidates`` the segments with h >= threshold
    (and h > 0), best first."""

    h: np.ndarray
    m: np.ndarray
    n: np.ndarray
    r: np.ndarray
    threshold: float
    candidates: np.ndarray

    @property
    def best(self) -> int | None:
        """The best accepted segment, or None."""
        return int(self.candidates[0]) if len(self.candidates) else None

    def ranked(self) -> list[dict]:
        """The accepted segments, best first, as plain records."""
        return [{"segment": int(s), "h": float(self.h[s]), "m": int(self.m[s]), "n": int(self.n[s]),
                 "r": float(self.r[s])} for s in self.candidates]


def score_segments(shot: Shot, polygon: np.ndarray, cloud: SegmentCloud | tuple, *,
                   threshold: float = DEFAULT_THRESHOLD, raster: int = 256,
                   occlusion: bool = True, facing: bool = True) -> SegmentScores:
    """Score every planar segment for the polygon (K, 2) sketched on ``shot`` (pixels of the shot's
    camera) by h = m r / n. ``cloud`` is a :class:`SegmentCloud` or (points, labels, planes).
    ``raster`` caps the cover grid: at most that many cells along the longer side of the polygon's
    bounding box (cells are a third of the segment's typical splat radius where that allows).
    ``occlusion``: leave out points hidden behind nearer points of the cloud (see the module
    docstring); False scores every point as the thesis does. ``facing``: skip segments whose plane
    turns its back on the camera (planes oriented outwards, as :func:`snapwright.recon.reconstruct`
    gives them); pass False for planes of arbitrary orientation."""
    if not isinstance(cloud, SegmentCloud):
        cloud = prepare_segment_cloud(*cloud)
    if not threshold >= 0:
        raise SnapwrightError(f"must be at least 0, got {threshold}", "threshold")
    if raster < 16:
        raise SnapwrightError(f"must be at least 16 cells, got {raster}", "raster")
    corners = check_sketch(polygon, "polygon")
    _check_sees(shot, corners)
    count = cloud.count
    m = np.zeros(count, dtype=np.int64)
    r = np.zeros(count)
    low, high = corners.min(axis=0), corners.max(axis=0)

    # culling: segments whose projected bounding box misses the polygon's box
    box = cloud.boxes
    idx = np.array([[i >> 2 & 1, i >> 1 & 1, i & 1] for i in range(8)])
    box_corners = box[:, 0, None, :] + (box[:, 1] - box[:, 0])[:, None, :] * idx[None, :, :]
    pix, depth = shot.project(box_corners.reshape(-1, 3))
    pix, depth = pix.reshape(count, 8, 2), depth.reshape(count, 8)
    margin = 0.05 * float(np.max(high - low))
    all_front = np.all(depth > 0, axis=1)
    with np.errstate(invalid="ignore"):
        missed = all_front & ((pix[:, :, 0].max(axis=1) < low[0] - margin) | (pix[:, :, 0].min(axis=1) > high[0] + margin) |
                              (pix[:, :, 1].max(axis=1) < low[1] - margin) | (pix[:, :, 1].min(axis=1) > high[1] + margin))
    behind = np.all(depth <= 0, axis=1)
    keep = ~missed & ~behind & (cloud.sizes > 0)
    if facing:
        keep &= cloud.planes[:, :3] @ shot.center - cloud.planes[:, 3] > 0
    live = np.flatnonzero(keep)
    if len(live):
        # every point of the live segments, projected at once
        starts, sizes = cloud.starts[live], cloud.sizes[live]
        owner = np.repeat(np.arange(len(live)), sizes)
        if int(sizes.sum()) == len(cloud.points):                # nothing culled: no gather
            pixels, depth = _project(shot, cloud.columns, cloud.centre)
        else:
            index = np.repeat(starts - np.cumsum(np.concatenate([[0], sizes[:-1]])), sizes) + np.arange(int(sizes.sum()))
            pixels, depth = _project(shot, cloud.columns[:, index], cloud.centre)
        focal = float(np.mean(np.diag(shot.camera.K)[:2]))
        spacing = cloud.spacing.astype(np.float32)[live][owner]
        low, high = low.astype(np.float32), high.astype(np.float32)      # float32 arithmetic from here
        # from here on only the points whose splat can reach the polygon's box (in front of the camera)
        with np.errstate(divide="ignore", invalid="ignore"):
            radius = focal * spacing / depth                                         # splat radius in pixels
            reach = (depth > 0) & (pixels[:, 0] >= low[0] - radius) & (pixels[:, 0] <= high[0] + radius) & \
                (pixels[:, 1] >= low[1] - radius) & (pixels[:, 1] <= high[1] + radius)
        if not reach.all():
            rows = np.flatnonzero(reach)
            pixels, depth, radius, owner, spacing = pixels[rows], depth[rows], radius[rows], owner[rows], spacing[rows]
        if occlusion:
            keep = _unoccluded(pixels, depth, radius, low, high, raster, 3.0 * spacing + 0.01 * depth)
            pixels, radius, owner = pixels[keep], radius[keep], owner[keep]
        in_box = np.flatnonzero((pixels[:, 0] >= low[0]) & (pixels[:, 0] <= high[0]) &
                                (pixels[:, 1] >= low[1]) & (pixels[:, 1] <= high[1]))
        inside = in_box[_inside(corners, pixels[in_box])]
        m[live] = np.bincount(owner[inside], minlength=len(live))
        seen = np.flatnonzero(m[live] > 0)
        if len(seen):
            r[live[seen]] = _fill_ratios(corners, low, high, raster, pixels, radius, owner, seen)
    n = cloud.sizes.astype(np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.where(n > 0, m * r / np.maximum(n, 1), 0.0)
    accepted = np.flatnonzero((h >= threshold) & (h > 0))
    candidates = accepted[np.argsort(-h[accepted], kind="stable")]
    return SegmentScores(h, m, n, r, float(threshold), candidates)


def _project(shot: Shot, columns: np.ndarray, centre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`Shot.project` of (3, N) float32 point rows relative to ``centre``, element by element
    in float32: a BLAS product of an (N, 3) array starts threads, which on a busy machine made
    projecting 100 000 points 10-20 times slower (measured: 25-50 ms against 2-3 ms); a pinhole
    camera skips the lens model. Pixels (N, 2) and depths (N,), float32."""
    R = shot.R.astype(np.float32)
    t = (shot.R @ centre + shot.t).astype(np.float32)
    x, y, z = columns
    depth = R[2, 0] * x + R[2, 1] * y + R[2, 2] * z + t[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        inverse = np.float32(1.0) / depth
    pixels = np.empty((len(depth), 2), dtype=np.float32)
    for axis in (0, 1):
        pixels[:, axis] = (R[axis, 0] * x + R[axis, 1] * y + R[axis, 2] * z + t[axis]) * inverse
    camera = shot.camera
    if camera.model not in ("SIMPLE_PINHOLE", "PINHOLE"):
        return camera.pixels(camera.distort(pixels.astype(np.float64))).astype(np.float32), depth
    K = camera.K.astype(np.float32)
    pixels *= (K[0, 0], K[1, 1])
    pixels += (K[0, 2], K[1, 2])
    return pixels, depth


def _fill_ratios(corners, low, high, raster, pixels, radius, owner, seen) -> np.ndarray:
    """Fill ratio of the polygon by each seen segment's splats (see the module docstring); the
    points (``pixels``, ``radius``, ``owner``: their segment, sorted) are those that reach the box.

    Cell sizes are quantised to steps of 2^(1/4) so that the polygon's mask is rasterised once per
    size; each segment then works on the window of the grid its splats can reach."""
    extent = float(np.max(high - low))
    finest = extent / raster
    coarsest = int(np.floor(4 * np.log2(raster / 16.0)))
    wanted_segment = np.zeros(int(owner.max(initial=0)) + 1, dtype=bool)
    wanted_segment[seen] = True
    rows = np.flatnonzero(wanted_segment[owner])                # sorted by segment (owner is)
    owners = owner[rows]
    first = np.searchsorted(owners, seen)                     # each seen segment's run in rows
    counts = np.diff(np.append(first, len(rows)))
    splat = radius[rows]
    # cells about a third of the mean splat radius, within [extent / raster, extent / 16]
    mean_splat = np.add.reduceat(splat, first) / np.maximum(counts, 1)
    wanted = np.maximum(mean_splat / 3.0, finest)
    levels = np.clip(np.floor(4 * np.log2(wanted / finest)), 0, coarsest).astype(np.int64)
    cell_of = finest * 2.0 ** (levels / 4)
    row_cell = np.repeat(cell_of, counts)
    cells = np.floor((pixels[rows] - low) / row_cell[:, None]).astype(np.int64)
    reach_cells = splat / row_cell
    cmin_x, cmin_y = np.minimum.reduceat(cells[:, 0], first), np.minimum.reduceat(cells[:, 1], first)
    cmax_x, cmax_y = np.maximum.reduceat(cells[:, 0], first), np.maximum.reduceat(cells[:, 1], first)
    far = np.ceil(np.maximum.reduceat(reach_cells, first)).astype(np.int64)
    # per segment, all at once: its grid's size, the output window (where its splats can reach inside
    # the mask's grid) and the grid around it that holds every point whose splat reaches the window
    width = np.ceil((high[0] - low[0]) / cell_of).astype(np.int64) + 1
    height = np.ceil((high[1] - low[1]) / cell_of).astype(np.int64) + 1
    margin = np.minimum(far, np.maximum(width, height)) + 1
    x0, x1 = np.maximum(cmin_x - margin, 0), np.minimum(cmax_x + margin + 1, width)
    y0, y1 = np.maximum(cmin_y - margin, 0), np.minimum(cmax_y + margin + 1, height)
    gx0, gy0 = np.minimum(np.maximum(x0 - margin, cmin_x), x0), np.minimum(np.maximum(y0 - margin, cmin_y), y0)
    gx1, gy1 = np.maximum(np.minimum(x1 + margin, cmax_x + 1), x1), np.maximum(np.minimum(y1 + margin, cmax_y + 1), y1)
    # each point in its segment's grid, and whether it falls inside it
    cx, cy = cells[:, 0] - np.repeat(gx0, counts), cells[:, 1] - np.repeat(gy0, counts)
    good = (cx >= 0) & (cx < np.repeat(gx1 - gx0, counts)) & (cy >= 0) & (cy < np.repeat(gy1 - gy0, counts))
    masks: dict[int, tuple[np.ndarray, int]] = {}
    ratios = np.zeros(len(seen))
    bounds = np.column_stack([levels, first, counts, x0, x1, y0, y1, gx0, gx1, gy0, gy1]).tolist()
    for k, (level, start, count, x0, x1, y0, y1, gx0, gx1, gy0, gy1) in enumerate(bounds):
        if level not in masks:
            cell = float(cell_of[k])
            mask = np.zeros((int(height[k]), int(width[k])), dtype=np.uint8)
            grid_corners = (corners - low) / cell - 0.5          # cell centres at integers for OpenCV
            cv2.fillPoly(mask, [np.round(grid_corners * 16).astype(np.int32)], 1, lineType=cv2.LINE_8, shift=4)
            masks[level] = (mask.astype(bool), int(np.count_nonzero(mask)))
        mask, area = masks[level]
        if area == 0 or count == 0 or x1 <= x0 or y1 <= y0:
            continue
        run = slice(start, start + count)
        inside = good[run]
        px, py, r = cx[run][inside], cy[run][inside], reach_cells[run][inside]
        if len(px) == 0:
            continue
        # a cell is covered when the nearest occupied cell's splat reaches it
        free = np.ones((gy1 - gy0, gx1 - gx0), dtype=np.uint8)
        free[py, px] = 0
        distance, label = cv2.distanceTransformWithLabels(free, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL)
        splat_of = np.zeros(len(px) + 1)      # labels number the occupied cells from 1
        np.maximum.at(splat_of, label[py, px], r)
        window = (slice(y0 - gy0, y1 - gy0), slice(x0 - gx0, x1 - gx0))
        cover = distance[window] <= splat_of[label[window]]
        ratios[k] = float(np.count_nonzero(cover & mask[y0:y1, x0:x1])) / area
    return ratios


def _unoccluded(pixels, depth, radius, low, high, raster, tolerance) -> np.ndarray:
    """(N,) False for points that lie more than ``tolerance`` behind the nearest splat of the cloud
    at their pixel: a depth buffer of the points near the polygon on the finest grid, each point
    written into its cell, spread by a minimum filter of twice the larger splat radii (the upper
    quartile, of at most 4096 of them: the near surface's), so that a sampled surface covers nearly
    all of itself. Points off the grid are kept."""
    visible = np.ones(len(pixels), dtype=bool)
    if len(pixels) == 0:
        return visible
    cell = float(np.max(high - low)) / raster
    width = int(np.ceil((high[0] - low[0]) / cell)) + 1
    height = int(np.ceil((high[1] - low[1]) / cell)) + 1
    cells = np.floor((pixels - low) / cell).astype(np.int64)
    rows = np.flatnonzero((cells[:, 0] >= 0) & (cells[:, 0] < width) & (cells[:, 1] >= 0) & (cells[:, 1] < height))
    if len(rows) == 0:
        return visible
    flat = cells[rows, 1] * width + cells[rows, 0]
    buffer = np.full(height * width, np.inf, dtype=np.float32)
    np.minimum.at(buffer, flat, depth[rows].astype(np.float32))
    buffer = buffer.reshape(height, width)
    sample = radius[rows][::max(1, len(rows) // 4096)]
    size = int(np.clip(np.round(2.0 * np.percentile(sample, 75) / cell), 0, 32))
    if size > 0:
        buffer = cv2.erode(buffer, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * size + 1, 2 * size + 1)))
    nearest = buffer.reshape(-1)[flat]
    visible[rows] = depth[rows] <= nearest + tolerance[rows]
    return visible


def _inside(corners: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(N,) whether each point lies inside the polygon (even-odd crossings, edge by edge over all
    points at once; a self-intersecting sketch counts what an odd number of its loops cover)."""
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(len(points), dtype=bool)
    for (ax, ay), (bx, by) in zip(corners, np.roll(corners, -1, axis=0)):
        if ay == by:
            continue                                  # a level edge crosses no horizontal ray
        crosses = (ay > y) != (by > y)
        inside ^= crosses & (x < ax + (y - ay) * ((bx - ax) / (by - ay)))
    return inside


def _check_sees(shot: Shot, corners: np.ndarray) -> None:
    """A SnapwrightError when the polygon lies wholly outside the shot's image."""
    width, height = shot.camera.width, shot.camera.height
    if corners[:, 0].max() < 0 or corners[:, 0].min() > width or corners[:, 1].max() < 0 or corners[:, 1].min() > height:
        raise SnapwrightError(f"the polygon lies outside the {width} x {height} image", f"shot {shot.name}")


def lift_to_plane(shot: Shot, pixels: np.ndarray, plane) -> np.ndarray:
    """(K, 3) world points where the rays through (K, 2) ``pixels`` of ``shot`` meet ``plane``
    (a :class:`snapwright.model.Plane` or (4,) nx ny nz d). A SnapwrightError when a ray runs
    parallel to the plane or meets it behind the camera (the shot does not see the polygon on it)."""
    row = plane_array([plane])[0]
    normal, offset = row[:3], row[3]
    pixels = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    if not np.all(np.isfinite(pixels)):
        raise SnapwrightError("NaN or infinite pixel coordinates", "pixels")
    rays = shot.ray(pixels)
    centre = shot.center
    towards = rays @ normal
    if np.any(np.abs(towards) < 1e-9):
        raise SnapwrightError("a corner's ray runs parallel to the plane", f"shot {shot.name}")
    s = (offset - centre @ normal) / towards
    if np.any(s <= 0):
        raise SnapwrightError(f"{int(np.sum(s <= 0))} corner ray(s) meet the plane behind the camera: "
                              "the shot does not see the polygon on that plane", f"shot {shot.name}")
    return centre + s[:, None] * rays


@dataclass(frozen=True)
class SingleShotPolygon:
    """A polygon lifted from one shot: ``corners`` (K, 3), the ``plane`` (4,) used, the ``segment``
    it came from (None for a given plane) and the ``scores`` (None for a given plane)."""

    corners: np.ndarray
    plane: np.ndarray
    segment: int | None
    scores: SegmentScores | None


def single_shot_polygon(shot: Shot, polygon: np.ndarray, cloud: SegmentCloud | tuple | None = None, *,
                        plane=None, segment: int | None = None, threshold: float = DEFAULT_THRESHOLD,
                        raster: int = 256, occlusion: bool = True, facing: bool = True) -> SingleShotPolygon:
    """The sketched ``polygon`` (K, 2) in 3D: on ``plane`` when given (the plane of an existing
    polygon, 6.4.3), else on the plane of ``segment`` or of the best accepted segment of ``cloud``
    (6.4.2). A SnapwrightError when no segment passes ``threshold``."""
    corners = check_sketch(polygon, "polygon")
    if plane is not None:
        _check_sees(shot, corners)
        row = plane_array([plane])[0]
        return SingleShotPolygon(lift_to_plane(shot, corners, row), row, None, None)
    if cloud is None:
        raise SnapwrightError("give a plane or the segmented cloud to choose one from", "cloud")
    if not isinstance(cloud, SegmentCloud):
        cloud = prepare_segment_cloud(*cloud)
    scores = score_segments(shot, corners, cloud, threshold=threshold, raster=raster, occlusion=occlusion,
                            facing=facing)
    if segment is None:
        if scores.best is None:
            best = int(np.argmax(scores.h)) if len(scores.h) else -1
            found = f"the best scores h = {scores.h[best]:.3f}" if best >= 0 else "the cloud has no segments"
            raise SnapwrightError(f"no planar segment passes the threshold {threshold:g} ({found}); "
                                  "sketch the polygon in further shots or pick a plane", "polygon")
        segment = scores.best
    if not 0 <= segment < cloud.count:
        raise SnapwrightError(f"no segment {segment} ({cloud.count} segments)", "segment")
    row = cloud.planes[segment]
    return SingleShotPolygon(lift_to_plane(shot, corners, row), row, int(segment), scores)

