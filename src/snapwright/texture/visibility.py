"""Which texels of a polygon a shot sees, and which the sun lights, against the model itself.

Both are the same computation in texel space, exact for planar polygons: every other polygon of
the model is clipped to the part that lies between the light and the texel's plane and projected
through the light onto that plane (central projection from a camera centre, parallel projection
along a sun direction); the union of those projections, rasterized into the texel grid, is what
is occluded (from the camera) or in cast shadow (from the sun). A shot sees a texel when the
texel faces it, lies inside its (undistorted) frame and is not occluded.
"""

from __future__ import annotations


import numpy as np

from snapwright.photo.network import Shot
from snapwright.texture.grid import TexelGrid, rasterize

NEAR = 0.05          # metres: the camera's near plane
CLEARANCE = 1e-4     # x the light's distance: polygons closer to the plane than this do not occlude
FAR_CLIP = 1e-3      # occluders are clipped this fraction short of a camera's own plane


class Occluders:
    """The model's polygons as occluders: every ring's vertices stacked, so that the polygons
    that cannot matter for a grid are culled with a few array operations."""

    def __init__(self, polygons: list[tuple[int, list[np.ndarray]]]) -> None:
        self.ids = np.array([pid for pid, _ in polygons], dtype=np.int64)
        self.rings = [[np.asarray(r, np.float64) for r in rings] for _, rings in polygons]
        counts = [sum(len(r) for r in rings) for rings in self.rings]
        self.vertices = np.concatenate([np.concatenate(r) for r in self.rings]) if polygons else np.zeros((0, 3))
        self.starts = np.r_[0, np.cumsum(counts)[:-1]].astype(np.int64) if polygons else np.zeros(0, np.int64)

    def __len__(self) -> int:
        return len(self.ids)


def clip_ring(ring: np.ndarray, value: np.ndarray) -> np.ndarray:
    """The part of a closed (k, D) ring where the (k,) ``value``, linear along the ring's edges,
    is <= 0 (Sutherland-Hodgman; clipping by a half-space keeps even-odd regions of several rings
    intact). Extra columns of ``ring`` (a height, say) are interpolated with the corners."""
    if value.max() <= 0:
        return ring
    if value.min() > 0:
        return ring[:0]
    corners, values = ring.tolist(), value.tolist()      # a few corners: plain Python is quicker
    out = []
    count = len(corners)
    for a in range(count):
        b = a + 1 if a + 1 < count else 0
        va, vb = values[a], values[b]
        if va <= 0:
            out.append(corners[a])
        if (va <= 0) != (vb <= 0):
            share = va / (va - vb)
            out.append([x + share * (y - x) for x, y in zip(corners[a], corners[b])])
    return np.array(out)


def projected_occluders(grid: TexelGrid, plane: tuple[np.ndarray, float], occluders: Occluders,
                        light: np.ndarray, own: int | None) -> np.ndarray:
    """(height, width) bool: texels of the grid (on ``plane`` = (unit normal, offset)) that the
    other ``occluders`` hide from ``light``, a homogeneous (4,) point: (centre, 1) for a camera,
    (towards the sun, 0) for the sun. The light must lie on the plane's front side."""
    normal, offset = plane
    point = bool(light[3])
    reach = float(normal @ light[:3] - offset * light[3])       # the light's height over the plane
    low = CLEARANCE * (reach if point else 1.0)
    high = reach * (1 - FAR_CLIP) if point else np.inf
    mask = np.zeros((grid.height, grid.width), np.uint8)
    if not len(occluders):
        return mask.astype(bool)
    heights = occluders.vertices @ normal - offset
    top = np.maximum.reduceat(heights, occluders.starts)
    bottom = np.minimum.reduceat(heights, occluders.starts)
    candidates = (top > low) & (bottom < high) & (occluders.ids != own)
    candidates &= _in_beam(grid, occluders, light)
    # occluders wholly between the plane and the light need no clipping: their projected
    # corners' bounding box says at once whether they reach the grid
    whole = candidates & (bottom > low) & (top < high)
    if whole.any():
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):   # the others' are not used
            dropped = grid.to_texels(_drop(occluders.vertices, heights, light, reach))
        x0 = np.minimum.reduceat(dropped[:, 0], occluders.starts)
        x1 = np.maximum.reduceat(dropped[:, 0], occluders.starts)
        y0 = np.minimum.reduceat(dropped[:, 1], occluders.starts)
        y1 = np.maximum.reduceat(dropped[:, 1], occluders.starts)
        away = (x1 < 0) | (y1 < 0) | (x0 > grid.width) | (y0 > grid.height)
        candidates &= ~(whole & away)
    for k in np.flatnonzero(candidates):
        rings = []
        start = occluders.starts[k]
        for ring in occluders.rings[k]:
            height = heights[start:start + len(ring)]
            start += len(ring)
            if not whole[k]:   # the part between the plane and the light, its heights carried along
                clipped = clip_ring(np.column_stack([ring, height]), low - height)
                if point and len(clipped):
                    clipped = clip_ring(clipped, clipped[:, 3] - high)
                ring, height = clipped[:, :3], clipped[:, 3]
            if len(ring) >= 3:
                rings.append(grid.to_texels(_drop(ring, height, light, reach)))
        if rings:
            fill_union(mask, rings)
    return mask.astype(bool)


def _in_beam(grid: TexelGrid, occluders: Occluders, light: np.ndarray) -> np.ndarray:
    """(len(occluders),) bool: not wholly outside one side of the beam from ``light`` through the
    grid's rectangle (the planes through the light and each side of the rectangle): only those
    can cover a texel."""
    corners = grid.rectangle()
    inside = corners.mean(axis=0)
    keep = np.ones(len(occluders), bool)
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        if light[3]:
            normal = np.cross(a - light[:3], b - light[:3])
        else:
            normal = np.cross(light[:3], b - a)
        side = np.sign(normal @ (inside - a))
        outside = side * ((occluders.vertices - a) @ normal) < -1e-9 * np.linalg.norm(normal)
        keep &= ~np.logical_and.reduceat(outside, occluders.starts)
    return keep


def _drop(points: np.ndarray, heights: np.ndarray, light: np.ndarray, reach: float) -> np.ndarray:
    """(N, 3) points at ``heights`` over the plane projected onto it through ``light``: through
    a camera centre c, c + (x - c) reach / (reach - height); along a sun direction s,
    x - s height / (n . s)."""
    if light[3]:
        return light[:3] + (points - light[:3]) * (reach / (reach - heights))[:, None]
    return points - np.outer(heights / reach, light[:3])


def fill_union(mask: np.ndarray, rings: list[np.ndarray]) -> None:
    """Add the even-odd region of texel-coordinate ``rings`` to the uint8 ``mask`` (in place),
    rasterizing only over the rings' bounding box."""
    h, w = mask.shape
    corners = np.concatenate(rings)
    low, high = corners.min(axis=0), corners.max(axis=0)
    if high[0] < 0 or high[1] < 0 or low[0] > w or low[1] > h:
        return
    reach = 4 * max(w, h) + 64
    if low[0] < -reach or low[1] < -reach or high[0] > w + reach or high[1] > h + reach:
        # OpenCV's filling costs grow with the coordinates' range: clip far corners to the grid
        for axis, sign, limit in ((0, -1.0, 1.0), (0, 1.0, w + 1.0), (1, -1.0, 1.0), (1, 1.0, h + 1.0)):
            rings = [clip_ring(r, sign * r[:, axis] - limit) if len(r) else r for r in rings]
        rings = [r for r in rings if len(r) >= 3]
        if not rings:
            return
        corners = np.concatenate(rings)
    x0, y0 = np.maximum(np.floor(corners.min(axis=0)).astype(int) - 1, 0)
    x1 = min(int(np.ceil(corners[:, 0].max())) + 1, mask.shape[1])
    y1 = min(int(np.ceil(corners[:, 1].max())) + 1, mask.shape[0])
    if x1 <= x0 or y1 <= y0:
        return
    crop = np.zeros((y1 - y0, x1 - x0), np.uint8)
    rasterize(crop, [r - (x0, y0) for r in rings])
    mask[y0:y1, x0:x1] |= crop


def frame_footprint(grid: TexelGrid, shot: Shot, margin: float) -> list[np.ndarray]:
    """The texel-coordinate polygon of the grid's part that lies in front of ``shot`` (a pinhole
    shot) and inside its frame shrunk by ``margin`` pixels: the grid's rectangle clipped by the
    view frustum's planes."""
    K = shot.camera.K
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    w, h = shot.camera.width, shot.camera.height
    # camera-space half-spaces a . X >= 0 (X = R x + t): inside the frame, and the near plane
    sides = [np.array([fx, 0.0, cx - margin]), np.array([-fx, 0.0, w - margin - cx]),
             np.array([0.0, fy, cy - margin]), np.array([0.0, -fy, h - margin - cy])]
    ring = grid.rectangle()
    for a in sides:
        ring = clip_ring(ring, -(ring @ (shot.R.T @ a) + a @ shot.t)) if len(ring) else ring
    if len(ring):
        ring = clip_ring(ring, NEAR - (ring @ shot.R[2] + shot.t[2]))
    return [grid.to_texels(ring)] if len(ring) >= 3 else []


def seen_by(grid: TexelGrid, plane: tuple[np.ndarray, float], shot: Shot, occluders: Occluders,
            own: int | None, margin: float) -> np.ndarray | None:
    """(height, width) bool: texels the pinhole ``shot`` sees (facing it, in its frame, not
    occluded by the other polygons); None when it sees none of the grid."""
    normal, offset = plane
    if float(normal @ shot.center) - offset <= NEAR:
        return None                                    # the shot looks at the polygon's back
    footprint = frame_footprint(grid, shot, margin)
    if not footprint:
        return None
    seen = grid.rasterize(footprint)
    if not seen.any():
        return None
    hidden = projected_occluders(grid, plane, occluders, np.r_[shot.center, 1.0], own)
    seen[hidden] = 0
    return seen.astype(bool)
